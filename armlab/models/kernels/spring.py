"""The S1 spring (2.3)-(2.4) compiled: its share G_s of G (2.6).

Reference: :func:`armlab.models.spring.spring_gravity_term` (NumPy), which
:func:`spring_torque` repeats operation for operation
(tests/models/kernels/test_spring_kernels.py: equal to round-off; bit for bit where
NumPy's and the C library's cos, sin, sqrt agree, as on the machine the README's
figures come from). Its derivative, for the energy gradient, is the NumPy
:func:`armlab.models.spring.spring_gravity_term_dq` only (its docstring says why).

The kernels take the spring as :func:`spring_vector` makes it, with the index of the
joint it acts on (Baxter's S1, ``ArmDynamics.spring_indices``); an arm without the
spring passes :func:`spring_vector` (None), whose ``on`` flag is 0.
"""

from __future__ import annotations

import math

import numpy as np

from armlab.models.numba_cache import njit


def spring_vector(params) -> np.ndarray:
    """The spring as the kernels take it: [k_eq, x0, a, b, psi_sign, on]
    (all zeros when ``params`` is None: no spring)."""
    if params is None:
        return np.zeros(6)
    return np.array([params.k_eq, params.x0, params.a, params.b, params.psi_sign, 1.0])


def spring_site(dyn) -> tuple[np.ndarray, int]:
    """(spring vector, joint index) of an ArmDynamics: its spring on its first spring
    joint, or no spring (index 0, unused)."""
    if dyn.spring is None or not dyn.spring_indices:
        return spring_vector(None), 0
    return spring_vector(dyn.spring), int(dyn.spring_indices[0])


@njit(cache=True, inline="always")
def spring_torque(spring, q):
    """G_s(q): the spring's share of G at joint angle q, N m (``spring`` with on = 1)."""
    k_eq, x0, a, b, sig = spring[0], spring[1], spring[2], spring[3], spring[4]
    theta = 0.5 * math.pi + sig * q
    length = math.sqrt(a * a + b * b - 2.0 * a * b * math.cos(theta))
    return -sig * k_eq * (x0 - length) * a * b * math.sin(theta) / length


@njit(cache=True)
def add_spring(spring, site, q, tau):
    """tau[k, site] += G_s(q[k, site]): the spring added to the links' inverse dynamics,
    q and tau of shape (M, n). Nothing is done when the spring is off."""
    if spring[5] <= 0.0:
        return
    for k in range(q.shape[0]):
        tau[k, site] += spring_torque(spring, q[k, site])
