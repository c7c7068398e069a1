"""``armlab energy ...`` and ``armlab bench energy``: keys, files, one-line errors."""

import json

import pytest

from armlab.cli import main


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_nominal_keys_and_switches(capsys, tmp_path):
    code, out, _ = run(capsys, "energy", "nominal", "--json", "--out", str(tmp_path))
    r = json.loads(out)
    assert code == 0
    for key in ("energy_J", "per_joint_J", "spring", "hand", "gravity_mps2", "dt_s", "t_f_s",
                "limit_violations"):
        assert key in r
    assert r["spring"] is True and r["hand"] is False and r["t_f_s"] == 8.0
    assert sum(r["per_joint_J"].values()) == pytest.approx(r["energy_J"], rel=1e-12)
    assert (tmp_path / "torques.png").stat().st_size > 0
    assert json.loads((tmp_path / "nominal.json").read_text())["energy_J"] == r["energy_J"]
    code, out, _ = run(capsys, "energy", "nominal", "--no-spring", "--no-hand", "--json")
    off = json.loads(out)
    assert off["spring"] is False and off["energy_J"] > r["energy_J"]


@pytest.mark.parametrize("argv, needle", [
    (["energy", "nominal", "--N", "0"], "'0'"),
    (["energy", "nominal", "--N", "-3"], "'-3'"),
    (["energy", "nominal", "--dt", "0"], "'0'"),
    (["energy", "nominal", "--dt", "-0.01"], "'-0.01'"),
    (["energy", "nominal", "--B", "0.01,0.01"], "7 entries, got 2"),
    (["energy", "nominal", "--B", "0.01,0.01,0.01,0.01,0.01,0.01,0.9"], "0.9"),
    (["energy", "nominal", "--B", "0.001,0.01,0.01,0.01,0.01,0.01,0.01"], "0.001"),
    (["energy", "optimize", "--method", "simplex"], "'simplex'"),
    (["energy", "sensitivity", "--method", "fast"], "'fast'"),
    (["energy", "time-energy", "--gamma", "-1"], "'-1'"),
])
def test_bad_input_is_one_line_and_exit_2(capsys, argv, needle):
    code, out, err = run(capsys, *argv)
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and err.startswith("armlab: error:") and needle in err


def test_bench_energy_keys(capsys):
    code, out, _ = run(capsys, "bench", "energy", "--quick", "--json")
    r = json.loads(out)
    assert code == 0
    for key in ("energy_eval_ms", "gradient_ms", "drake_loop_ms", "speedup_vs_drake_loop"):
        assert r[key] > 0
    assert r["speedup_vs_drake_loop"] == pytest.approx(r["drake_loop_ms"] / r["energy_eval_ms"])


def test_optimize_es_keys_files_and_saving(capsys, tmp_path):
    code, out, _ = run(capsys, "energy", "optimize", "--method", "es", "--json", "--out",
                       str(tmp_path))
    r = json.loads(out)
    assert code == 0
    for key in ("method", "B", "energy_J", "nominal_energy_J", "saving_pct", "evaluations",
                "wall_s", "seed", "within_bounds"):
        assert key in r
    assert r["method"] == "es" and r["within_bounds"] and r["stopped_by"] == "stopping rule"
    assert r["saving_pct"] > 10.0 and r["es_scheme"] == "averaged"
    assert r["evaluations"] == r["es_evaluations"] + r["design_evaluations"]
    assert r["design_evaluations"] == 15 and r["iterations"] <= r["es_evaluations"]
    for name in ("B", "energy", "paths", "torques"):
        assert (tmp_path / f"optimize_es_{name}.png").stat().st_size > 0
    saved = json.loads((tmp_path / "optimize_es.json").read_text())
    assert saved["energy_J"] == r["energy_J"]


@pytest.mark.parametrize("method", ["ga", "ga-islands"])
def test_optimize_ga_small(capsys, method):
    code, out, _ = run(capsys, "energy", "optimize", "--method", method, "--population", "20",
                       "--generations", "3", "--seed", "1", "--json")
    r = json.loads(out)
    assert code == 0 and r["method"] == method and r["generations"] == 3
    assert r["islands"] == (4 if method == "ga-islands" else 1)
    # elitism: the best never gets worse, and the result is the last best
    best = r["best_history_J"]
    assert len(best) == 3 and all(b <= a for a, b in zip(best, best[1:]))
    assert r["energy_J"] == pytest.approx(best[-1], rel=1e-12)
    # three small generations already beat the nominal motion (38.7 J) by > 2 J
    assert r["energy_J"] < r["nominal_energy_J"] - 2.0


def test_optimize_nlp_small(capsys):
    code, out, _ = run(capsys, "energy", "optimize", "--method", "nlp", "--starts", "1",
                       "--no-spring", "--json")
    r = json.loads(out)
    assert code == 0 and r["spring"] is False and r["saving_pct"] > 0
    assert r["limit_bounds"]["B_velocity_limit"][0] > r["limit_bounds"]["B_max"][0]


@pytest.mark.parametrize("extra, needle", [
    (["--es-phases", "0,0,0,0,0,0,3.1416"], "phi[6]"),
    (["--es-h", "1.5"], "0 < h < 1"),
    (["--es-amplitude", "900"], "does not fit"),
    (["--es-scheme", "plain", "--es-amplitude", "900"], "does not fit"),
    (["--es-sigma", "-1"], "'-1'"),
    (["--es-phases", "0,0"], "phi must have 7 entries"),
])
def test_bad_es_design_is_one_line_and_exit_2(capsys, extra, needle):
    code, out, err = run(capsys, "energy", "optimize", "--method", "es", *extra)
    assert code == 2 and out == "" and err.count("\n") == 1 and needle in err


def test_sensitivity_command(capsys, tmp_path):
    code, out, _ = run(capsys, "energy", "sensitivity", "--method", "morris", "--samples", "4",
                       "--json", "--out", str(tmp_path))
    r = json.loads(out)
    assert code == 0 and r["method"] == "morris" and "B_dominates_C" in r
    assert (tmp_path / "sensitivity_morris_indices.png").stat().st_size > 0


@pytest.mark.parametrize("argv, needle", [
    (["energy", "sensitivity", "--method", "sobol", "--samples", "24"], "power of 2"),
    (["energy", "sensitivity", "--c-range", "3,2"], "C range"),
    (["energy", "sensitivity", "--c-range", "3"], "LO,HI"),
])
def test_sensitivity_bad_input(capsys, argv, needle):
    code, out, err = run(capsys, *argv)
    assert code == 2 and out == "" and err.count("\n") == 1 and needle in err


@pytest.mark.slow
def test_time_energy_command(capsys, tmp_path):
    code, out, _ = run(capsys, "energy", "time-energy", "--tf-model", "settle", "--json",
                       "--out", str(tmp_path))
    r = json.loads(out)
    m = r["models"]["settle"]
    assert code == 0 and m["nlp"]["time_energy"] < m["nominal"]["time_energy"]
    assert m["es"]["time_energy"] < m["nominal"]["time_energy"]


def test_ctrl_c_leaves_no_partial_output(tmp_path):
    import signal
    import subprocess
    import sys
    import time

    out = tmp_path / "run"
    proc = subprocess.Popen([sys.executable, "-m", "armlab.cli", "energy", "optimize",
                             "--method", "ga", "--tol-fun", "0", "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(6.0)  # imports, then inside the generations
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "interrupted" in err
    assert not out.exists() or list(out.iterdir()) == []


def test_bench_es_keys(capsys):
    code, out, _ = run(capsys, "bench", "es", "--repeat", "1", "--json")
    r = json.loads(out)
    assert code == 0 and r["map"] == "energy"
    assert r["es_iterations"] < r["es_evaluations"] < 2 * r["es_iterations"]
    assert abs(r["es_gap_to_reference"]) < 5e-3
    assert 0 < r["simulator_overhead_ms_per_iteration"] < r["es_ms_per_iteration"]


ON_PLANT_KEYS = ("B", "energy_J", "nominal_energy_J", "saving_pct", "evaluations", "wall_s",
                 "plant_energy_J", "model_energy_J", "tracking_max_abs_error_rad", "saturated")


def test_optimize_on_plant_nlp_keys(capsys, tmp_path):
    """--on-plant --method nlp: SNOPT on the model, executed on the plant (B*_model)."""
    code, out, _ = run(capsys, "energy", "optimize", "--on-plant", "--method", "nlp",
                       "--starts", "2", "--friction", "0.5,0.3", "--json", "--out",
                       str(tmp_path))
    r = json.loads(out)
    assert code == 0
    for key in ON_PLANT_KEYS:
        assert key in r, key
    assert r["on_plant"] is True and r["plant"]["plant"]["coulomb_Nm"] == 0.3
    # friction costs energy the model does not see
    assert r["plant_energy_J"] > r["model_energy_J"] + 1.0
    assert r["energy_J"] == r["plant_energy_J"] and r["saturated"] is False
    assert json.loads((tmp_path / "optimize_on_plant_nlp.json").read_text())["B"] == r["B"]


@pytest.mark.slow
def test_optimize_on_plant_es_reaches_the_plant_optimum(capsys):
    code, out, _ = run(capsys, "energy", "optimize", "--on-plant", "--method", "es",
                       "--friction", "0.5,0.3", "--json")
    r = json.loads(out)
    assert code == 0 and r["stopped_by"] == "stopping rule"
    # the plant's optimum (oracle, executed): 34.759 J; B*_model executed: 35.285 J
    assert r["plant_energy_J"] < 34.759 * 1.01


@pytest.mark.slow
def test_compare_on_plant_rows(capsys):
    code, out, _ = run(capsys, "energy", "compare-on-plant", "--friction", "0.5,0.3",
                       "--starts", "4", "--json")
    r = json.loads(out)
    assert code == 0
    names = [x["name"] for x in r["rows"]]
    assert names == ["nominal", "model-optimum", "es-on-plant", "plant-optimum",
                     "fitted-model-optimum"]
    for x in r["rows"]:
        for key in ("B", "plant_energy_J", "model_energy_J", "tracking_max_abs_error_rad",
                    "evaluations", "wall_s"):
            assert key in x
    assert r["es_within_1pct_of_plant_optimum"] is True
    assert abs(r["oracle_check"]["relative_difference"]) < 1e-3


@pytest.mark.slow
def test_compare_on_plant_noise_seeds_keys_and_worker_invariance(capsys):
    """2 s motions, 2 noise seeds: the distribution's keys, one run record per seed, and
    the same numbers on 1 or 2 workers (each seed's noise is keyed by its evaluations)."""
    argv = ["energy", "compare-on-plant", "--friction", "0.5,0.3", "--noise", "0.01",
            "--N", "200", "--starts", "1", "--noise-seeds", "2", "--json"]
    results = []
    for workers in ("1", "2"):
        code, out, _ = run(capsys, *argv, "--workers", workers)
        assert code == 0
        results.append(json.loads(out))
    es = results[0]["es"]
    for key in ("median_gap_pct", "p90_gap_pct", "min_gap_pct", "max_gap_pct",
                "fraction_below_model_optimum", "fraction_below_plant_optimum_on_noisy_plant"):
        assert key in es
    assert [x["seed"] for x in es["runs"]] == [0, 1] and es["seeds"] == 2
    assert es["min_gap_pct"] <= es["median_gap_pct"] <= es["p90_gap_pct"] <= es["max_gap_pct"]
    assert results[0]["model_optimum"]["gap_to_plant_optimum_pct"] > -1e-6  # B* is optimal
    for a, b in zip(es["runs"], results[1]["es"]["runs"]):
        assert a["B"] == b["B"] and a["noisy_plant_energy_J"] == b["noisy_plant_energy_J"]
