"""Every desired path armlab builds declares the same interface."""

from __future__ import annotations

import numpy as np
import pytest

from armlab.paths import DesiredPath
from armlab.paths.pick_place import HeldPath, PickPlacePath, joint_space_path
from armlab.paths.scurve import SCurvePath
from armlab.paths.step import StepPath


def _paths():
    from armlab.models.dynamics import ArmDynamics
    from armlab.optimization.trajectory import seed_trajectory

    pick = PickPlacePath()
    return {"pick_place": pick, "held": HeldPath(pick, 0.5),
            "joint_space": joint_space_path(ArmDynamics("right")),
            "scurve": SCurvePath(seed_trajectory(), 6.0),
            "step": StepPath(np.zeros(7), 0.02, 3.0)}


@pytest.mark.parametrize("name", ["pick_place", "held", "joint_space", "scurve", "step"])
def test_every_path_is_a_desired_path_and_holds_its_end(name):
    path = _paths()[name]
    assert isinstance(path, DesiredPath)
    q, v, a = path.sample_many([0.0, path.duration, path.duration + 1.0])
    np.testing.assert_allclose(q[0], path.q(0.0), rtol=0, atol=1e-12)
    np.testing.assert_allclose(q[1], q[2], rtol=0, atol=1e-9)
    assert np.asarray(path.start).shape == q[0].shape
