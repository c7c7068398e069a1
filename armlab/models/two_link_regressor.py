"""Exact linear parametrizations of the two-link arm in ``theta = [a1, a2, a3, a4]``.

M, C and G of (4.42)-(4.44) are linear in the lumped parameters, M and C in the four
inertial ones and G in the two gravity coefficients ``b = [b1, b2]``, which armlab
treats as known (the seed's four unknowns (4.50) are inertial; its (4.49) has no
gravity term at all). Three regressors follow, each an identity, not an approximation:

* momentum ``M(q, theta) qd = Phi(q, qd) theta``;
* ``C(q, qd, theta)^T qd = Psi(q, qd) theta``, so that ``p = M qd`` obeys
  ``pdot = tau + C^T qd - G`` (because ``Mdot = C + C^T``) and
  ``(Phi(t) - Phi(s) - int_s^t Psi) theta = int_s^t (tau - G)``: the BaLSI identity
  ``p(t, s) = q(t, s) theta`` of (4.11)-(4.13) without joint accelerations;
* Slotine-Li ``M(q, theta) a + C(q, qd, theta) w = Y(q, qd, w, a) theta``.

They return NumPy arrays of shape (2, 4).
"""

from __future__ import annotations

import math

import numpy as np

N_PARAMS = 4
PARAM_NAMES = ("a1", "a2", "a3", "a4")


def momentum_regressor(q2: float, v1: float, v2: float) -> np.ndarray:
    """``Phi`` with ``M(q, theta) qd = Phi theta``."""
    c2, s2 = math.cos(q2), math.sin(q2)
    r1 = 2.0 * v1 + v2
    return np.array([[v1, v2, c2 * r1, s2 * r1],
                     [0.0, v1 + v2, c2 * v1, s2 * v1]])


def momentum_and_coriolis_rows(q2: float, v1: float, v2: float) -> np.ndarray:
    """``Phi`` and ``Psi`` flattened row-major into one array of 16 (the identifier's
    hot loop: one allocation instead of two nested-list conversions)."""
    c2, s2 = math.cos(q2), math.sin(q2)
    r1 = 2.0 * v1 + v2
    k = v1 * (v1 + v2)
    return np.array([v1, v2, c2 * r1, s2 * r1, 0.0, v1 + v2, c2 * v1, s2 * v1,
                     0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -k * s2, k * c2])


def slotine_li_regressor(q2: float, v1: float, v2: float, w1: float, w2: float,
                         acc1: float, acc2: float) -> np.ndarray:
    """``Y`` with ``M(q, theta) acc + C(q, qd, theta) w = Y theta`` (w: reference rate)."""
    c2, s2 = math.cos(q2), math.sin(q2)
    # C w = C_h [-v2 w1 - (v1 + v2) w2, v1 w1] with C_h = a3 s2 - a4 c2
    cw1 = -v2 * w1 - (v1 + v2) * w2
    cw2 = v1 * w1
    r1 = 2.0 * acc1 + acc2
    return np.array([[acc1, acc2, c2 * r1 + s2 * cw1, s2 * r1 - c2 * cw1],
                     [0.0, acc1 + acc2, c2 * acc1 + s2 * cw2, s2 * acc1 - c2 * cw2]])
