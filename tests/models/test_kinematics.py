"""Batched forward kinematics against MultibodyPlant.CalcPointsPositions."""

import numpy as np
import pytest

from armlab.models.kinematics import ArmChainFK


@pytest.mark.parametrize("arm", ["right", "left"])
@pytest.mark.parametrize("frame", ["gripper", "hand", "wrist", "lower_forearm", "upper_forearm",
                                   "lower_elbow", "upper_elbow", "lower_shoulder"])
def test_batched_fk_matches_drake(arm, frame):
    fk = ArmChainFK(arm, frame)
    plant = fk.plant
    ctx = plant.CreateDefaultContext()
    Q = np.random.default_rng(7).uniform(fk.lower, fk.upper, size=(50, 7))
    poses = fk.poses(Q)
    end = plant.GetFrameByName(f"{arm}_{frame}")
    for q, X in zip(Q, poses):
        plant.SetPositions(ctx, q)
        expected = plant.CalcRelativeTransform(ctx, plant.world_frame(), end).GetAsMatrix4()
        np.testing.assert_allclose(X, expected, rtol=0, atol=1e-12)


def test_arms_are_mirror_images():
    right, left = ArmChainFK("right"), ArmChainFK("left")
    q = np.zeros(7)
    pr, pl = right.position(q), left.position(q)
    # exact but for the URDF's rpy = 1.57079632679, which is pi/2 to 5e-12 only
    np.testing.assert_allclose(pr * [1, -1, 1], pl, rtol=0, atol=1e-10)
