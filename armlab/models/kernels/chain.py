"""The constants of a serial arm as the compiled kernels take them, read from Pinocchio.

:class:`ChainConstants` reads every constant (joint placements, masses, centres of
mass, inertias, armature, gravity) from the Pinocchio model that
:class:`armlab.models.dynamics.ArmDynamics` builds from the arm's URDF, so a
perturbed model (:mod:`armlab.models.perturb`) is read as it is; nothing is copied by
hand.

Any serial chain of revolute joints is accepted. Pinocchio builds a URDF joint as
``JointModelRX``/``RY``/``RZ`` when its axis is a frame axis and as
``JointModelRevoluteUnaligned`` otherwise; the kernels know one joint, revolute about
z, so each joint frame is *canonicalized* at read time: rotated by R_a, with
R_a e_z = axis, so that its axis becomes z. With R_a (R_p) for the joint (its parent),

    R0' = R_p^T R0 R_a,   P' = R_p^T P,   com' = R_a^T com,   I' = R_a^T I R_a,

the base frame (and so gravity) untouched. The rotation about the axis by q is
R_a Rz(q) R_a^T, so the link moves exactly as before, and the joint torque
S^T f = axis . n is unchanged: joint-space results (M, C, G, tau, qdd of (2.5)) are
those of the model. A joint already about +z keeps its constants bit for bit (R_a = 1
is not applied); one about another frame axis is rotated by a signed permutation,
which is exact.

Prismatic joints are refused with a one-line error naming the joint: the kernels
implement revolute joints only (use the Pinocchio reference, e.g. the predictor's
``backend="python"``, for an arm with a slider).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from armlab.errors import ArmlabInputError

_REVOLUTE = ("JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRevoluteUnaligned")
_PRISMATIC = ("JointModelPX", "JointModelPY", "JointModelPZ", "JointModelPrismaticUnaligned")

#: Exact rotations (rows) taking e_z to a signed frame axis.
_AXIS_ROTATIONS = {
    (0.0, 0.0, 1.0): None,  # already canonical: not applied
    (1.0, 0.0, 0.0): ((0.0, 0.0, 1.0), (0.0, 1.0, 0.0), (-1.0, 0.0, 0.0)),   # Ry(+90 deg)
    (-1.0, 0.0, 0.0): ((0.0, 0.0, -1.0), (0.0, 1.0, 0.0), (1.0, 0.0, 0.0)),  # Ry(-90 deg)
    (0.0, 1.0, 0.0): ((1.0, 0.0, 0.0), (0.0, 0.0, 1.0), (0.0, -1.0, 0.0)),   # Rx(-90 deg)
    (0.0, -1.0, 0.0): ((1.0, 0.0, 0.0), (0.0, 0.0, -1.0), (0.0, 1.0, 0.0)),  # Rx(+90 deg)
    (0.0, 0.0, -1.0): ((1.0, 0.0, 0.0), (0.0, -1.0, 0.0), (0.0, 0.0, -1.0)),  # Rx(180 deg)
}


def axis_rotation(axis) -> np.ndarray | None:
    """A rotation R with R e_z = ``axis`` (unit), or None when the axis is +z.

    Signed frame axes get exact signed permutations; any other axis the shortest
    rotation (Rodrigues), taken from -axis when axis_z < 0 so that 1 + cos never
    vanishes.
    """
    u = np.asarray(axis, dtype=float)
    key = tuple(float(x) + 0.0 for x in u)  # + 0.0 turns -0.0 into 0.0
    if key in _AXIS_ROTATIONS:
        rows = _AXIS_ROTATIONS[key]
        return None if rows is None else np.array(rows)
    u = u / np.linalg.norm(u)
    flip = u[2] < 0.0
    w = -u if flip else u
    k = np.array([-w[1], w[0], 0.0])  # e_z x w
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    R = np.eye(3) + K + K @ K / (1.0 + w[2])
    return R @ np.diag([1.0, -1.0, -1.0]) if flip else R


@dataclass(frozen=True)
class ChainConstants:
    """Constants of a serial chain of revolute-z joints (canonicalized, module
    docstring), one row per joint, base to tip (Pinocchio's order).

    Attributes:
        R0: (n, 3, 3) rotation of joint i's frame in its parent's at q_i = 0.
        P: (n, 3) position of joint i's frame in its parent's.
        mass: (n,) link masses, kg.
        com: (n, 3) centres of mass in the link frames, m.
        inertia: (n, 3, 3) rotational inertias about the centres of mass, kg m^2.
        armature: (n,) rotor inertias added to the joint-space inertia, kg m^2.
        gravity: (3,) gravity in the base frame, m/s^2.
        axes: (n, 3) the joint axes in the model's own joint frames (before
            canonicalization), for reference.
        names: the joint names.
    """

    R0: np.ndarray
    P: np.ndarray
    mass: np.ndarray
    com: np.ndarray
    inertia: np.ndarray
    armature: np.ndarray
    gravity: np.ndarray
    axes: np.ndarray
    names: tuple[str, ...]

    @property
    def n(self) -> int:
        return self.mass.size

    @property
    def packed(self) -> tuple:
        """The constants as every kernel takes them:
        (R0, P, mass, com, inertia, armature, gravity)."""
        return (self.R0, self.P, self.mass, self.com, self.inertia, self.armature,
                self.gravity)

    @classmethod
    def from_model(cls, model, who: str = "the compiled dynamics") -> "ChainConstants":
        """Read a Pinocchio model of a serial chain of revolute joints (any axes).

        Raises:
            ArmlabInputError: one line naming the joint, for a branching chain, a
                prismatic joint or any other joint type.
        """
        n = model.njoints - 1
        for i in range(1, n + 1):
            kind = model.joints[i].shortname()
            if model.parents[i] != i - 1:
                raise ArmlabInputError(
                    f"{who} needs a serial chain of revolute joints; joint "
                    f"{model.names[i]!r} ({kind}) has parent {model.parents[i]}, not "
                    f"{i - 1}")
            if kind in _PRISMATIC:
                raise ArmlabInputError(
                    f"{who} takes revolute joints only; joint {model.names[i]!r} is "
                    "prismatic (the seed design's predictor runs such an arm on the "
                    "Pinocchio reference: --predictor-backend python)")
            if kind not in _REVOLUTE:
                raise ArmlabInputError(
                    f"{who} needs a serial chain of revolute joints; joint "
                    f"{model.names[i]!r} is {kind}")
        data = model.createData()
        pin.forwardKinematics(model, data, pin.neutral(model))
        axes = np.array([np.asarray(data.joints[i].S).reshape(6)[3:] for i in range(1, n + 1)],
                        dtype=float).reshape(n, 3)
        rng = range(1, n + 1)
        R0 = np.array([model.jointPlacements[i].rotation for i in rng], dtype=float)
        P = np.array([model.jointPlacements[i].translation for i in rng], dtype=float)
        com = np.array([model.inertias[i].lever for i in rng], dtype=float)
        inertia = np.array([model.inertias[i].inertia for i in rng], dtype=float)
        parent = None  # R_a of the previous joint (None: identity, the base frame)
        for i in range(n):
            Ra = axis_rotation(axes[i])
            if parent is not None:
                R0[i] = parent.T @ R0[i]
                P[i] = parent.T @ P[i]
            if Ra is not None:
                R0[i] = R0[i] @ Ra
                com[i] = Ra.T @ com[i]
                inertia[i] = Ra.T @ inertia[i] @ Ra
            parent = Ra
        arr = np.ascontiguousarray
        return cls(
            R0=arr(R0.reshape(n, 3, 3)), P=arr(P.reshape(n, 3)),
            mass=np.array([model.inertias[i].mass for i in rng], dtype=float),
            com=arr(com.reshape(n, 3)), inertia=arr(inertia.reshape(n, 3, 3)),
            armature=np.array(model.armature, dtype=float).copy(),
            gravity=np.array(model.gravity.linear, dtype=float),
            axes=axes, names=tuple(model.names[i] for i in rng),
        )
