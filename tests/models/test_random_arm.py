"""Generated arms: one text per index, loadable, 5-7 joints, inertias valid, actuators
that can hold the arm in any sampled pose."""

import numpy as np
import pytest

from armlab.errors import ArmlabInputError
from armlab.models.dynamics import ArmDynamics
from armlab.models.random_arm import EFFORT_MARGIN, RandomArm, random_arm, random_arm_urdf

INDICES = list(range(10))


def test_the_text_depends_on_the_index_only():
    assert random_arm_urdf(3) == random_arm_urdf(3)
    assert len({random_arm_urdf(k) for k in INDICES}) == len(INDICES)


@pytest.mark.parametrize("index", INDICES)
def test_a_generated_arm_loads_with_5_to_7_joints_and_holds_itself(tmp_path, index):
    """The loader's checks (positive mass, positive-definite inertia, triangle
    inequality) pass; every sampled pose's gravity torque is within 1 / EFFORT_MARGIN
    of the effort limit (the limits bound the stretched arm's gravity)."""
    dyn = ArmDynamics("right", RandomArm(index).options(tmp_path))
    assert 5 <= dyn.n <= 7
    lo, hi = dyn.lower, dyn.upper
    assert np.all(lo < 0) and np.all(hi > 0)
    rng = np.random.default_rng(100 + index)
    worst = max(np.max(np.abs(dyn.gravity(rng.uniform(lo, hi))) / dyn.effort_limits)
                for _ in range(50))
    assert worst <= 1.0 / EFFORT_MARGIN + 1e-9


def test_the_file_is_rewritten_only_when_its_text_differs(tmp_path):
    arm = RandomArm(1)
    path = arm.options(tmp_path).urdf
    stamp = path.stat().st_mtime_ns
    arm.options(tmp_path)
    assert path.stat().st_mtime_ns == stamp
    path.write_text("stale")
    assert arm.options(tmp_path).urdf.read_text() == random_arm_urdf(1)


@pytest.mark.parametrize("bad", [-1, 1.5, True, "2"])
def test_a_bad_index_is_one_line(bad):
    with pytest.raises(ArmlabInputError, match="index") as info:
        random_arm_urdf(bad)
    assert "\n" not in str(info.value)


def test_names_resolve():
    assert random_arm("random_12") == RandomArm(12)
    assert random_arm("ur5") is None and random_arm("random_x") is None
