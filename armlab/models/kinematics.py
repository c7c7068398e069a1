"""Batched forward kinematics of one Baxter arm, read off a MultibodyPlant.

The chain's fixed transforms and joint axes are taken from the finalized plant
(``frame_on_parent``, ``frame_on_child``, ``revolute_axis``), so the URDF stays the only
source; the batch evaluation is plain NumPy over many configurations at once (a
million samples in about a second), which a per-sample plant call cannot match.
``tests/models/test_kinematics.py`` checks it against ``CalcPointsPositions``.
"""

from __future__ import annotations

import numpy as np
from pydrake.multibody.tree import RevoluteJoint

from armlab.models.baxter import make_baxter_plant
from armlab.models.baxter_urdf import arm_joint_names, check_arm
from armlab.models.options import ModelOptions
from armlab.validation import as_vector


def _homogeneous(X) -> np.ndarray:
    return X.GetAsMatrix4()


class ArmChainFK:
    """Batched FK of ``<arm>_<frame>`` (default: the gripper endpoint) in the world.

    Args:
        arm: ``"right"`` or ``"left"``.
        frame: name suffix of the end frame, e.g. ``"gripper"``, ``"hand"`` or an
            inner link such as ``"lower_elbow"`` (then only the joints before it move
            it; ``poses`` still takes all 7 columns).
    """

    def __init__(self, arm: str = "right", frame: str = "gripper"):
        check_arm(arm)
        plant = make_baxter_plant(arm, ModelOptions(spring=None))
        context = plant.CreateDefaultContext()
        self.arm = arm
        self.plant = plant
        joints = [plant.GetJointByName(n) for n in arm_joint_names(arm)]
        for a, b in zip(joints, joints[1:]):
            if b.parent_body().index() != a.child_body().index():
                raise ValueError(f"{b.name()} does not follow {a.name()} in the chain")
        world = plant.world_frame()
        self._X_W_P0 = _homogeneous(plant.CalcRelativeTransform(
            context, world, joints[0].parent_body().body_frame()))
        self._fixed_before = []
        self._fixed_after = []
        self._axes = []
        for j in joints:
            if not isinstance(j, RevoluteJoint):
                raise ValueError(f"{j.name()} is not revolute")
            self._fixed_before.append(_homogeneous(j.frame_on_parent().GetFixedPoseInBodyFrame()))
            self._fixed_after.append(_homogeneous(
                j.frame_on_child().GetFixedPoseInBodyFrame().inverse()))
            self._axes.append(np.asarray(j.revolute_axis(), dtype=float))
        end = plant.GetFrameByName(f"{arm}_{frame}")
        # A frame on an inner link (e.g. the elbow) moves with the joints up to that
        # link only: keep the chain up to the joint whose child carries the frame.
        children = [j.child_body().index() for j in joints]
        parent_joint = {plant.get_joint(i).child_body().index(): plant.get_joint(i)
                        for i in plant.GetJointIndices()}
        body = end.body().index()
        while body not in children and body != joints[0].parent_body().index():
            if body not in parent_joint:
                raise ValueError(f"{arm}_{frame} is not on the arm's chain")
            body = parent_joint[body].parent_body().index()  # up through welds
        self.num_joints = children.index(body) + 1 if body in children else 0
        self._fixed_before = self._fixed_before[:self.num_joints]
        self._fixed_after = self._fixed_after[:self.num_joints]
        self._axes = self._axes[:self.num_joints]
        last = joints[self.num_joints - 1].child_body() if self.num_joints else \
            joints[0].parent_body()
        self._X_L_E = _homogeneous(plant.CalcRelativeTransform(context, last.body_frame(), end))
        self.lower = plant.GetPositionLowerLimits()
        self.upper = plant.GetPositionUpperLimits()

    def poses(self, Q) -> np.ndarray:
        """World poses (N, 4, 4) of the end frame for configurations Q (N, 7)."""
        Q = np.atleast_2d(np.asarray(Q, dtype=float))
        if Q.shape[1] != 7:
            raise ValueError(f"configurations must have 7 columns, got {Q.shape[1]}")
        n = Q.shape[0]
        T = np.broadcast_to(self._X_W_P0, (n, 4, 4)).reshape(-1, 4)
        for k, (Xb, Xa, axis) in enumerate(zip(self._fixed_before, self._fixed_after, self._axes)):
            # (N, 4, 4) @ (4, 4) as one (4N, 4) @ (4, 4) product; the joint rotation
            # T R = T + sin(q) T K + (1 - cos(q)) T K^2 (Rodrigues) stays vectorized.
            T = T @ Xb
            K, K2 = _rodrigues_generators(axis)
            s = np.repeat(np.sin(Q[:, k]), 4)[:, None]
            c = np.repeat(1.0 - np.cos(Q[:, k]), 4)[:, None]
            T = T + s * (T @ K) + c * (T @ K2)
            T = T @ Xa
        return (T @ self._X_L_E).reshape(n, 4, 4)

    def positions(self, Q) -> np.ndarray:
        """World positions (N, 3) of the end frame."""
        return self.poses(Q)[:, :3, 3]

    def position(self, q) -> np.ndarray:
        """World position of the end frame for one configuration."""
        return self.positions(as_vector("q", q, 7)[None, :])[0]


def _rodrigues_generators(axis: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """K and K^2 (4x4, zero translation) of the rotation about unit ``axis``."""
    k = axis / np.linalg.norm(axis)
    K = np.zeros((4, 4))
    K[:3, :3] = [[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]]
    return K, K @ K
