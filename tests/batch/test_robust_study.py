"""Issue 11's study through the sweep machinery: the box as a sweep, its summary
against the targets, the design maps, the CLI's part names."""

import json

import numpy as np
import pytest

from armlab.batch import robust_study as rs
from armlab.batch.maps import design_map
from armlab.batch.runner import run_sweep
from armlab.batch.spec import load_sweep
from armlab.batch.store import ResultStore
from armlab.cli import main
from armlab.commands import delay_robust
from armlab.errors import ArmlabInputError
from armlab.experiments import robust_delay as rd


def test_cli_part_names_are_the_studys():
    assert delay_robust.PARTS == rs.PARTS
    assert delay_robust.DEFAULT_PARTS == rs.DEFAULT_PARTS
    assert delay_robust.REALISM == tuple(rs.REALISM)


@pytest.mark.parametrize("fast, interior, n", [(True, 8, 16), (False, 0, 90), (False, 8, 98)])
def test_box_sweep_is_the_grid_plus_seeded_interior_points(fast, interior, n):
    s = rs.box_sweep("robust", "friction", fast, interior, seed=0)
    assert len(s.scenarios) == n
    p = s.scenarios[-1].params
    assert p["friction_viscous"] == 0.5 and p["friction_coulomb"] == 0.3 and p["saturate"]
    assert p["noise"] == 1e-3 and p["delay"] == 1.0 and p["design"] == "robust"
    again = rs.box_sweep("robust", "friction", fast, interior, seed=0)
    assert [x.id for x in again.scenarios] == [x.id for x in s.scenarios]
    if interior and not fast:
        other = rs.box_sweep("robust", "friction", fast, interior, seed=1)
        assert other.scenarios[-1].id != s.scenarios[-1].id
        e = [x.params["model_error"] for x in s.scenarios[90:]]
        assert all(-0.2 <= v <= 0.2 for v in e)


def test_summary_counts_a_diverged_point_as_a_miss():
    rows = [{"payload_kg": 0.0, "status": "ok", "max_abs_error_rad": 0.01,
             "max_abs_error_S0_W1_rad": 0.01},
            {"payload_kg": 0.0, "status": "diverged", "max_abs_error_rad": None,
             "max_abs_error_S0_W1_rad": None},
            {"payload_kg": 1.0, "status": "ok", "max_abs_error_rad": 0.09,
             "max_abs_error_S0_W1_rad": 0.02}]
    s = rd.summarize_box(rows)
    assert not s["no_payload"]["all_within"] and s["no_payload"]["diverged"] == 1
    assert s["no_payload"]["worst_rad"] is None
    assert s["payload"]["all_within"] and s["payload"]["worst_rad"] == 0.09


def test_summary_counts_a_poor_point_with_its_figure_and_not_within():
    """A "poor" point (ran to the end, tail above the ok bound) keeps its error in the
    worst figure and is not "within", even when its error is under the box's bound."""
    rows = [{"payload_kg": 1.0, "status": "ok", "max_abs_error_rad": 0.05,
             "max_abs_error_S0_W1_rad": 0.05, "max_abs_error_since_arrival_rad": 0.3,
             "max_abs_error_since_arrival_S0_W1_rad": 0.3},
            {"payload_kg": 1.0, "status": "poor", "max_abs_error_rad": 0.132,
             "max_abs_error_S0_W1_rad": 0.08, "max_abs_error_since_arrival_rad": 0.4,
             "max_abs_error_since_arrival_S0_W1_rad": 0.38}]
    s = rd.summarize_box(rows)["payload"]
    assert s["poor"] == 1 and s["ok"] == 1 and s["diverged"] == 0
    assert s["worst_rad"] == 0.132 and not s["all_within"]
    assert s["worst_S0_W1_rad"] == 0.08 and s["all_within_S0_W1"]
    assert s["worst_since_arrival_rad"] == 0.4 and s["worst_since_arrival_S0_W1_rad"] == 0.38
    rows[1]["status"] = "poor"
    rows[1]["max_abs_error_rad"] = 0.09  # under the box's 0.1 bound, still not "ok"
    assert not rd.summarize_box(rows)["payload"]["all_within"]


@pytest.mark.parametrize("bad", [dict(parts=("box", "everything")), dict(designs=("best",)),
                                 dict(realism=("ice",)), dict(workers=0), dict(interior=-1)])
def test_study_config_rejects_bad_values(bad):
    with pytest.raises(ArmlabInputError):
        rs.RobustStudyConfig(**bad)


def test_noise_map_from_a_sweep(tmp_path):
    """The fast noise sweep: the seed design diverges under 1e-3 rad of noise at D = 1 s,
    the robust one stays within 2.5 mrad with exact models; the map is written."""
    sweep = load_sweep("robust-noise-fast")
    run_sweep(sweep, tmp_path / "sw", workers=1, progress=False)
    store = ResultStore(tmp_path / "sw")
    res = {(s.params["design"], s.params["noise"], s.params["model_error"]):
           store.load(s)["result"] for s in sweep.scenarios}
    assert res[("seed", 0.001, 0.0)]["status"] == "diverged"
    assert res[("robust", 0.001, 0.0)]["status"] == "ok"
    assert res[("robust", 0.001, 0.0)]["max_abs_error_rad"] < 2.5e-3
    fig = design_map(store, sweep, tmp_path / "noise.png", "noise", "model_error", "noise")
    assert fig.stat().st_size > 10_000


def test_cli_growth_part(tmp_path, capsys):
    code = main(["delay", "robust", "--parts", "growth", "--out", str(tmp_path), "--json"])
    r = json.loads(capsys.readouterr().out)
    g = r["growth"]["summary"]
    assert code == 0
    # the bare arm is open-loop unstable along the path (the 1.4 / 3.5 1/s)
    np.testing.assert_allclose([g["median_1_s"], g["worst_1_s"]], [1.38, 3.45], atol=0.01)
    assert (tmp_path / "growth_rates.png").exists() and "robust_study.json" in r["files"]


@pytest.mark.slow
def test_cli_fast_box_without_friction(tmp_path, capsys):
    code = main(["delay", "robust", "--parts", "box", "--realism", "no-friction", "--fast",
                 "--out", str(tmp_path), "--json"])
    r = json.loads(capsys.readouterr().out)
    s = r["box"]["robust, no-friction"]["summary"]
    assert code == 0 and s["no_payload"]["diverged"] == 0 and s["payload"]["diverged"] == 0
    assert s["payload"]["all_within"]  # target (b) without friction, at the corners
    assert (tmp_path / "box_robust_no_friction.png").exists()
