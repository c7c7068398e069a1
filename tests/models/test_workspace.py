"""Workspace volumes (Sec. 2.2, Fig. 2.3)."""

import numpy as np
import pytest

from armlab.errors import ArmlabInputError
from armlab.models.workspace import sample_workspace, workspace_volumes


@pytest.fixture(scope="module")
def clouds():
    return sample_workspace(60_000, seed=1)


def test_volumes_are_consistent(clouds):
    v = workspace_volumes(clouds, 0.1)
    assert 0 < v["volume_common_m3"] < min(v["volume_right_m3"], v["volume_left_m3"])
    # the arms are mirror images: equal volumes up to sampling noise
    assert v["volume_right_m3"] == pytest.approx(v["volume_left_m3"], rel=0.03)
    # Baxter's reach is about 1.2 m from the shoulder: the workspace fits in that sphere
    assert v["volume_right_m3"] < 4 / 3 * np.pi * 1.3**3


def test_reach_is_within_the_arm_length(clouds):
    mount = np.array([0.024645 + 0.055695 * np.cos(-np.pi / 4),
                      -0.219645 + 0.055695 * np.sin(-np.pi / 4), 0.118588 + 0.011038])
    reach = np.linalg.norm(clouds["right"] - mount, axis=1)
    # straight-arm length S1 -> gripper along the links, from the URDF
    assert reach.max() < 0.27035 + 0.069 + 0.36442 + 0.069 + 0.37429 + 0.01 + 0.229525 + 0.025 + 0.05


def test_finer_voxels_give_smaller_volume(clouds):
    assert workspace_volumes(clouds, 0.05)["volume_right_m3"] < workspace_volumes(clouds, 0.1)["volume_right_m3"]


def test_same_seed_same_points():
    a, b = sample_workspace(1000, seed=5), sample_workspace(1000, seed=5)
    np.testing.assert_array_equal(a["right"], b["right"])
    assert not np.array_equal(a["right"], sample_workspace(1000, seed=6)["right"])


@pytest.mark.parametrize("bad", [0, -5, 2.5, "10"])
def test_bad_samples(bad):
    with pytest.raises(ArmlabInputError, match="samples"):
        sample_workspace(bad)


@pytest.mark.parametrize("bad", [0.0, -0.1, float("nan")])
def test_bad_resolution(clouds, bad):
    with pytest.raises(ArmlabInputError, match="resolution"):
        workspace_volumes(clouds, bad)
