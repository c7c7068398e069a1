"""The arm gallery: every listed chain of example-robot-data loads and passes the model
check; the command's bad input is one line."""

import pytest

from armlab.cli import main
from armlab.errors import ArmlabInputError
from armlab.experiments.arm_gallery import GalleryConfig, run_gallery
from armlab.models.gallery import ARMS, gallery_arm, gallery_root


def test_gallery_names_are_unique_and_every_urdf_is_installed():
    names = [a.name for a in ARMS]
    assert len(set(names)) == len(names)
    root = gallery_root()
    for arm in ARMS:
        assert (root / arm.urdf).is_file(), arm.urdf


def test_every_gallery_arm_loads_and_its_three_models_agree():
    """Drake, the Euler-Lagrange oracle and Pinocchio on every arm, and the regressor
    reproduces the model's torques (few states: the slow gallery has the full run)."""
    rows = run_gallery(GalleryConfig(checks=("verify", "regressor"), verify_samples=4)).rows
    for row in rows:
        assert "refused" not in row, row
        assert row["verify"]["max_rel_err"] <= 1e-9, row["arm"]["name"]
        assert row["regressor"]["max_rel_residual"] <= 1e-9, row["arm"]["name"]
        assert 0 < row["regressor"]["base_parameters"] <= 10 * row["dof"]


@pytest.mark.parametrize("kwargs,match", [(dict(arms=("nosuch",)), "unknown gallery arm"),
                                          (dict(checks=("fly",)), "unknown check"),
                                          (dict(workers=0), "workers")])
def test_bad_gallery_config_is_one_line(kwargs, match):
    with pytest.raises(ArmlabInputError, match=match) as info:
        GalleryConfig(**kwargs)
    assert "\n" not in str(info.value)


def test_arms_command_lists_and_refuses_an_unknown_arm(capsys):
    assert main(["arms", "--list"]) == 0
    assert gallery_arm("xarm7").urdf in capsys.readouterr().out
    assert main(["arms", "--arm-names", "nosuch"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "nosuch" in err[0]


@pytest.mark.slow
def test_robust_delay_loop_tracks_on_every_gallery_arm():
    """D = 1 s, robust design, exact model: ok on every arm, and its tail error within
    2x the delay-free exact-model loop's over the same window; +10 % link masses: ok
    (the tail figures of that case are the gallery table's, not asserted here)."""
    rows = run_gallery(GalleryConfig(checks=("delay",), workers=2)).rows
    for row in rows:
        name = row["arm"]["name"]
        assert "refused" not in row["delay"], (name, row["delay"])
        exact, wrong = row["delay"]["runs"]
        assert exact["status"] == "ok", (name, exact)
        assert exact["ratio_to_delay_free"] <= 2.0, (name, exact)
        assert wrong["status"] == "ok", (name, wrong)
