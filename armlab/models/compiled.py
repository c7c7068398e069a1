"""What the compiled (Numba) dynamics kernels share: the chain's constants, read from
the Pinocchio model, and the 3-vector primitives.

Kernels that use it: the batched RNEA of the energy cost
(:mod:`armlab.optimization.batched_rnea`), the articulated-body forward dynamics
(:mod:`armlab.models.compiled_aba`) and the predictor roll-out
(:mod:`armlab.controllers.predictor_kernels`).

Model source: :class:`ChainConstants` reads every constant (joint placements, axes,
masses, centres of mass, inertias, armature, gravity) from the Pinocchio model that
:class:`armlab.models.dynamics.ArmDynamics` builds from the project's URDF, so a
perturbed model (:mod:`armlab.models.perturb`) is read as it is; nothing is copied by
hand. Only serial chains of revolute-z joints (each Baxter arm) are accepted.

3-vectors are tuples (Numba keeps them in registers); the primitives are inlined into
the kernels that call them.

Kernels are cached on disk in a folder keyed by the hash of every kernel source
(:mod:`armlab.models.numba_cache`), so editing a shared primitive here never leaves a
stale kernel behind.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from armlab.models.numba_cache import njit

from armlab.errors import ArmlabInputError


@dataclass(frozen=True)
class ChainConstants:
    """Constants of a serial chain of revolute-z joints, one row per joint, in
    Pinocchio's (= armlab's, for one arm) joint order.

    Attributes:
        R0: (n, 3, 3) rotation of joint i's frame in its parent's at q_i = 0.
        P: (n, 3) position of joint i's frame in its parent's.
        mass: (n,) link masses, kg.
        com: (n, 3) centres of mass in the link frames, m.
        inertia: (n, 3, 3) rotational inertias about the centres of mass, kg m^2.
        armature: (n,) rotor inertias added to the joint-space inertia, kg m^2.
        gravity: (3,) gravity in the base frame, m/s^2.
    """

    R0: np.ndarray
    P: np.ndarray
    mass: np.ndarray
    com: np.ndarray
    inertia: np.ndarray
    armature: np.ndarray
    gravity: np.ndarray

    @property
    def n(self) -> int:
        return self.mass.size

    @classmethod
    def from_model(cls, model, who: str = "the compiled dynamics") -> "ChainConstants":
        """Read a Pinocchio model; a one-line error unless it is a serial revolute-z chain."""
        n = model.njoints - 1
        for i in range(1, n + 1):
            if model.parents[i] != i - 1 or model.joints[i].shortname() != "JointModelRZ":
                raise ArmlabInputError(
                    f"{who} needs a serial chain of revolute-z joints; joint "
                    f"{model.names[i]!r} is {model.joints[i].shortname()} with parent "
                    f"{model.parents[i]}")
        rng = range(1, n + 1)
        arr = np.ascontiguousarray
        return cls(
            R0=arr([model.jointPlacements[i].rotation for i in rng], dtype=float),
            P=arr([model.jointPlacements[i].translation for i in rng], dtype=float),
            mass=np.array([model.inertias[i].mass for i in rng], dtype=float),
            com=arr([model.inertias[i].lever for i in rng], dtype=float),
            inertia=arr([model.inertias[i].inertia for i in rng], dtype=float),
            armature=np.array(model.armature, dtype=float).copy(),
            gravity=np.array(model.gravity.linear, dtype=float),
        )


def spring_vector(params) -> np.ndarray:
    """The S1 spring (2.3)-(2.4) as the kernels take it: [k_eq, x0, a, b, psi_sign, on]
    (all zeros when there is no spring)."""
    if params is None:
        return np.zeros(6)
    return np.array([params.k_eq, params.x0, params.a, params.b, params.psi_sign, 1.0])


# -- 3-vector primitives (inlined) ---------------------------------------------------
@njit(cache=True, inline="always")
def v_cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


@njit(cache=True, inline="always")
def v_add(a, b):
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


@njit(cache=True, inline="always")
def v_sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


@njit(cache=True, inline="always")
def v_scale(k, a):
    return (k * a[0], k * a[1], k * a[2])


@njit(cache=True, inline="always")
def v_dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@njit(cache=True, inline="always")
def v_mat(R, x):
    """R x for a 3x3 array R."""
    return (R[0, 0] * x[0] + R[0, 1] * x[1] + R[0, 2] * x[2],
            R[1, 0] * x[0] + R[1, 1] * x[1] + R[1, 2] * x[2],
            R[2, 0] * x[0] + R[2, 1] * x[1] + R[2, 2] * x[2])


@njit(cache=True, inline="always")
def v_mat_T(R, x):
    """R^T x for a 3x3 array R."""
    return (R[0, 0] * x[0] + R[1, 0] * x[1] + R[2, 0] * x[2],
            R[0, 1] * x[0] + R[1, 1] * x[1] + R[2, 1] * x[2],
            R[0, 2] * x[0] + R[1, 2] * x[1] + R[2, 2] * x[2])


@njit(cache=True, inline="always")
def v_to_child(R0, c, s, x):
    """(R0 Rz(q))^T x, with c, s = cos q, sin q: a parent-frame vector in the child frame."""
    y = v_mat_T(R0, x)
    return (c * y[0] + s * y[1], c * y[1] - s * y[0], y[2])


@njit(cache=True, inline="always")
def v_to_parent(R0, c, s, x):
    """(R0 Rz(q)) x: a child-frame vector in the parent frame."""
    y = (c * x[0] - s * x[1], s * x[0] + c * x[1], x[2])
    return v_mat(R0, y)


@njit(cache=True, inline="always")
def spring_torque(spring, q2):
    """The S1 spring's share of G_2 (:func:`armlab.models.spring.spring_gravity_term_scalar`,
    same operations), for ``spring`` of :func:`spring_vector` with on = 1."""
    k_eq, x0, a, b, sig = spring[0], spring[1], spring[2], spring[3], spring[4]
    theta = 0.5 * math.pi + sig * q2
    length = math.sqrt(a * a + b * b - 2.0 * a * b * math.cos(theta))
    return -sig * k_eq * (x0 - length) * a * b * math.sin(theta) / length
