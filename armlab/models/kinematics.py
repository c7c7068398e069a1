"""Batched forward kinematics of one arm (a Baxter arm or any serial chain), read off
a MultibodyPlant.

The chain's fixed transforms and joint axes are taken from the finalized plant
(``frame_on_parent``, ``frame_on_child``, ``revolute_axis``), so the URDF stays the only
source; the batch evaluation is plain NumPy over many configurations at once (a
million samples in about a second), which a per-sample plant call cannot match.
``tests/models/test_kinematics.py`` checks it against ``CalcPointsPositions``.
"""

from __future__ import annotations

import numpy as np
from pydrake.multibody.tree import RevoluteJoint

from armlab.errors import ArmlabInputError
from armlab.models.arm import load_arm, sampling_bounds
from armlab.models.options import ModelOptions
from armlab.models.plant import make_arm_plant
from armlab.validation import as_vector


def _homogeneous(X) -> np.ndarray:
    return X.GetAsMatrix4()


class ArmChainFK:
    """Batched FK of a frame of the arm (default: its end effector) in the world.

    Args:
        arm: Baxter preset ``"right"`` or ``"left"`` (ignored for another arm).
        frame: the end frame: for a Baxter, a name suffix such as ``"gripper"`` (the
            endpoint), ``"hand"`` or an inner link such as ``"lower_elbow"``; for
            another arm a frame name. Default: the chain's end effector. An inner
            frame moves with the joints before it only; ``poses`` still takes all n
            columns.
        options: which URDF and chain (:class:`ModelOptions`); default Baxter.
    """

    def __init__(self, arm: str = "right", frame: str | None = None,
                 options: ModelOptions | None = None):
        options = (options or ModelOptions()).with_(spring=None)
        chain = load_arm(arm, options)
        if chain.preset == "both":
            raise ArmlabInputError("forward kinematics takes one arm, got 'both'")
        plant = make_arm_plant(arm, options)
        context = plant.CreateDefaultContext()
        self.arm = arm
        self.plant = plant
        self.chain = chain
        if frame is None:
            name = chain.end_effectors[0]
        elif chain.is_baxter and plant.HasFrameNamed(f"{chain.preset}_{frame}"):
            name = f"{chain.preset}_{frame}"
        else:
            name = frame
        if not plant.HasFrameNamed(name):
            raise ArmlabInputError(f"the arm ({chain.source!r}) has no frame {name!r}")
        self.frame_name = name
        joints = [plant.GetJointByName(n) for n in chain.joint_names]
        world = plant.world_frame()
        self._X_W_P0 = _homogeneous(plant.CalcRelativeTransform(
            context, world, joints[0].parent_body().body_frame()))
        self._fixed_before = []
        self._fixed_after = []
        self._axes = []
        for k, j in enumerate(joints):
            if not isinstance(j, RevoluteJoint):
                raise ArmlabInputError(f"forward kinematics handles revolute joints; "
                                       f"{j.name()!r} is {j.type_name()}")
            X = _homogeneous(j.frame_on_parent().GetFixedPoseInBodyFrame())
            if k > 0 and j.parent_body().index() != joints[k - 1].child_body().index():
                # welded links between two moving joints: their pose is fixed
                X = _homogeneous(plant.CalcRelativeTransform(
                    context, joints[k - 1].child_body().body_frame(),
                    j.parent_body().body_frame())) @ X
            self._fixed_before.append(X)
            self._fixed_after.append(_homogeneous(
                j.frame_on_child().GetFixedPoseInBodyFrame().inverse()))
            self._axes.append(np.asarray(j.revolute_axis(), dtype=float))
        end = plant.GetFrameByName(name)
        # A frame on an inner link (e.g. the elbow) moves with the joints up to that
        # link only: keep the chain up to the joint whose child carries the frame.
        children = [j.child_body().index() for j in joints]
        parent_joint = {plant.get_joint(i).child_body().index(): plant.get_joint(i)
                        for i in plant.GetJointIndices()}
        body = end.body().index()
        while body not in children and body != joints[0].parent_body().index():
            if body not in parent_joint:
                raise ArmlabInputError(f"frame {name!r} is not on the arm's chain")
            body = parent_joint[body].parent_body().index()  # up through welds
        self.num_joints = children.index(body) + 1 if body in children else 0
        self._fixed_before = self._fixed_before[:self.num_joints]
        self._fixed_after = self._fixed_after[:self.num_joints]
        self._axes = self._axes[:self.num_joints]
        last = joints[self.num_joints - 1].child_body() if self.num_joints else \
            joints[0].parent_body()
        self._X_L_E = _homogeneous(plant.CalcRelativeTransform(context, last.body_frame(), end))
        self.n = len(joints)
        self.lower, self.upper = sampling_bounds(plant.GetPositionLowerLimits(),
                                                 plant.GetPositionUpperLimits(),
                                                 chain.continuous)

    def poses(self, Q) -> np.ndarray:
        """World poses (N, 4, 4) of the end frame for configurations Q (N, n)."""
        Q = np.atleast_2d(np.asarray(Q, dtype=float))
        if Q.shape[1] != self.n:
            raise ArmlabInputError(f"configurations must have {self.n} columns, got "
                                   f"{Q.shape[1]}")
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
        return self.positions(as_vector("q", q, self.n)[None, :])[0]


def _rodrigues_generators(axis: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """K and K^2 (4x4, zero translation) of the rotation about unit ``axis``."""
    k = axis / np.linalg.norm(axis)
    K = np.zeros((4, 4))
    K[:3, :3] = [[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]]
    return K, K @ K
