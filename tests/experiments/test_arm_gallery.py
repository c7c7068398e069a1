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


def test_generated_arms_follow_the_named_ones_and_resolve_by_name():
    config = GalleryConfig(arms=("ur5", "random_4"), generated=2)
    assert [a.name for a in config.selected()] == ["ur5", "random_4", "random_0", "random_1"]
    assert len(GalleryConfig(generated=10).selected()) == len(ARMS) + 10
    with pytest.raises(ArmlabInputError, match="generated"):
        GalleryConfig(generated=-1)


#: The targets of the delay loop on every arm (gallery and generated), robust design,
#: D = 1 s: exact model ok, tail within 2x the delay-free loop's over the same part of
#: the motion, max |e| over [D, end] within 0.1 rad; +10 % link masses ok, tail within
#: 0.05 rad.
RATIO, WHOLE_RAD, WRONG_TAIL_RAD, GENERATED = 2.0, 0.1, 0.05, 10


@pytest.fixture(scope="module")
def delay_rows():
    rows = run_gallery(GalleryConfig(checks=("delay",), generated=GENERATED,
                                     workers=1)).rows
    assert len(rows) == len(ARMS) + GENERATED
    for row in rows:
        assert "refused" not in row and "refused" not in row["delay"], row
    return {row["arm"]["name"]: row["delay"]["runs"] for row in rows}


def _exact_misses(runs):
    exact = runs[0]
    return not (exact["status"] == "ok" and exact["ratio_to_delay_free"] <= RATIO
                and exact["max_abs_error_since_arrival_rad"] <= WHOLE_RAD)


def _wrong_misses(runs):
    wrong = runs[1]
    return not (wrong["status"] == "ok" and wrong["max_abs_error_rad"] <= WRONG_TAIL_RAD)


@pytest.mark.slow
def test_robust_delay_loop_meets_its_targets_on_every_gallery_arm(delay_rows):
    misses = [(a.name, delay_rows[a.name]) for a in ARMS
              if _exact_misses(delay_rows[a.name]) or _wrong_misses(delay_rows[a.name])]
    assert not misses, misses


@pytest.mark.slow
def test_robust_delay_loop_meets_its_exact_model_targets_on_the_generated_arms(delay_rows):
    misses = [(f"random_{k}", delay_rows[f"random_{k}"][0]) for k in range(GENERATED)
              if _exact_misses(delay_rows[f"random_{k}"])]
    assert not misses, misses


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="open: with +10 % link masses random_2 diverges at "
                                       "6.1 s (9 of the 10 generated arms meet 0.05 rad; "
                                       "docs/design.md, the arm gallery)")
def test_robust_delay_loop_meets_its_model_error_target_on_the_generated_arms(delay_rows):
    misses = [(f"random_{k}", delay_rows[f"random_{k}"][1]) for k in range(GENERATED)
              if _wrong_misses(delay_rows[f"random_{k}"])]
    assert not misses, misses
