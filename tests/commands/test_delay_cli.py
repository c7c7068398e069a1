"""``armlab delay run/study`` and ``armlab bench predictor``: keys, files, diverged runs as
results, one-line errors with exit status 2."""

import json

import pytest

from armlab.cli import main

RUN_KEYS = ("status", "diverged_at_s", "delay_s", "predictor", "max_abs_error_rad",
            "rms_error_rad", "peak_torque_Nm", "wall_s")


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_run_json_and_files(capsys, tmp_path):
    code, out, _ = run(capsys, "delay", "run", "--delay", "0.5", "--predictor", "rollout",
                       "--json", "--out", str(tmp_path))
    r = json.loads(out)
    assert code == 0
    for key in RUN_KEYS:
        assert key in r
    assert r["status"] == "ok" and r["diverged_at_s"] is None
    assert r["max_abs_error_rad"] < 5e-3 and len(r["peak_torque_Nm"]) == 7
    for name in ("joint_paths.png", "torques.png", "tracking_errors.png",
                 "prediction_error.png", "run.npz"):
        assert (tmp_path / name).read_bytes()[:4] in (b"\x89PNG", b"PK\x03\x04")
    saved = json.loads((tmp_path / "run.json").read_text())
    assert saved["max_abs_error_rad"] == r["max_abs_error_rad"]
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".") and p.name != ".armlab"]


def test_diverged_run_is_a_result(capsys, tmp_path):
    code, out, _ = run(capsys, "delay", "run", "--delay", "0.3", "--predictor", "none",
                       "--json", "--out", str(tmp_path))
    r = json.loads(out)
    assert code == 0 and r["status"] == "diverged"
    assert 0 < r["diverged_at_s"] < 6.0 and r["divergence_reason"]
    assert r["max_abs_error_rad"] is None
    assert (tmp_path / "joint_paths.png").exists() and (tmp_path / "run.json").exists()


def test_run_text_output(capsys, tmp_path):
    code, out, _ = run(capsys, "delay", "run", "--delay", "0.2", "--predictor", "none",
                       "--duration", "1", "--out", str(tmp_path))
    # stable for its first second (it diverges at 2.2 s), too short for the error window:
    # nothing to judge its tracking on, so not "ok"
    assert code == 0 and out.startswith("D = 0.2 s, design seed, predictor none: poor "
                                        "(the run ended before its tail window")
    assert "the error window [D + 3 s, end] was never reached" in out and "peak torque" in out


def test_same_seed_same_bytes(capsys, tmp_path):
    for d in ("a", "b"):
        run(capsys, "delay", "run", "--delay", "0.1", "--predictor", "integral", "--noise",
            "1e-4", "--seed", "3", "--duration", "1", "--out", str(tmp_path / d))
    assert (tmp_path / "a" / "run.json").read_bytes() == (tmp_path / "b" / "run.json").read_bytes()
    assert (tmp_path / "a" / "run.npz").read_bytes() == (tmp_path / "b" / "run.npz").read_bytes()


def test_study_margin_part(capsys, tmp_path):
    code, out, _ = run(capsys, "delay", "study", "--parts", "margin", "--json", "--out",
                       str(tmp_path))
    r = json.loads(out)
    assert code == 0
    assert r["delay_margin"]["first_unstable_delay_s"] == pytest.approx(0.11)
    # the simulated boundary lies within two periods of the linearized prediction
    assert r["uncompensated_smallest_unstable_s"] <= r["delay_margin"]["first_unstable_delay_s"] \
        + 0.03
    assert r["uncompensated_largest_stable_s"] >= r["delay_margin"]["sampled_margin_s"]
    assert (tmp_path / "delay_margin.png").exists()
    assert (tmp_path / "study.json").exists()


BAD = [
    (["--delay", "-0.1"], "-0.1"),
    (["--delay", "0.015"], "0.015"),
    (["--delay", "nan"], "nan"),
    (["--delay", "6"], "delay 6.0"),
    (["--delay", "2", "--duration", "1.5"], "delay 2.0"),
    (["--delay", "0.5", "--predictor", "magic"], "magic"),
    (["--delay", "0.5", "--model-error", "-1"], "-1"),
    (["--delay", "0.5", "--model-error", "-2.5"], "-2.5"),
    (["--delay", "0.5", "--noise", "-0.001"], "-0.001"),
    (["--delay", "0.5", "--payload", "-1"], "-1"),
    (["--delay", "0.5", "--assumed-delay", "0.333"], "0.333"),
    (["--delay", "0.5", "--method", "leapfrog"], "leapfrog"),
    (["--delay", "0.5", "--substeps", "0"], "0"),
    (["--delay", "0.5", "--alpha", "-3"], "-3"),
    (["--delay", "0.5", "--duration", "0"], "'0'"),
]


@pytest.mark.parametrize("argv,named", BAD, ids=[" ".join(a) for a, _ in BAD])
def test_bad_input_is_one_line_exit_2(capsys, tmp_path, argv, named):
    out_dir = tmp_path / "out"
    code, out, err = run(capsys, "delay", "run", *argv, "--out", str(out_dir))
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("armlab: error:")
    assert named in lines[0]
    assert out == "" and not out_dir.exists()


def test_bad_study_part(capsys, tmp_path):
    code, out, err = run(capsys, "delay", "study", "--parts", "everything", "--out",
                         str(tmp_path / "o"))
    assert code == 2 and "everything" in err and not (tmp_path / "o").exists()


def test_bench_predictor_json(capsys):
    code, out, _ = run(capsys, "bench", "predictor", "--steps", "3", "--repeat", "1",
                       "--no-closed-loop", "--json")
    r = json.loads(out)
    assert code == 0 and r["benchmark"] == "predictor"
    assert set(r["step_ms"]) >= {"rollout_heun2", "integral_rk4"}
    assert all(v > 0 for v in r["step_ms"].values())
    assert r["predictor_periods"] == 100


@pytest.mark.slow
def test_study_scenarios_and_equivalence(capsys, tmp_path):
    code, out, _ = run(capsys, "delay", "study", "--parts", "scenarios,equivalence", "--json",
                       "--out", str(tmp_path))
    r = json.loads(out)
    assert code == 0
    for p in ("rollout", "integral"):
        assert r["target_D1"][p]["ratio"] <= 2.0
    rows = {row["scenario"]: row for row in r["scenarios"]}
    for d in (0.8, 0.9, 1.0):
        assert rows[f"none, D = {d:g} s"]["status"] == "diverged"
        assert rows[f"rollout, D = {d:g} s"]["peak_torque_time_s"] == pytest.approx(d)
    gaps = [g["gap_q_rad"] for g in r["equivalence"]]
    assert all(a > 3 * b for a, b in zip(gaps, gaps[1:]))  # second order in the step


def test_design_flags_reach_the_json(capsys, tmp_path):
    """Issue 11's keys: design, output_delay_s, robot_model_error, plant (the realism
    switches); every switch set on the command line is the one the run used."""
    code, out, _ = run(capsys, "delay", "run", "--delay", "0.3", "--design", "robust",
                       "--robot-model-error", "0.05", "--friction", "0.2,0.1", "--saturate",
                       "--quantize", "1e-4", "--output-delay", "0.1", "--damping",
                       "--local-damping", "10", "--duration", "1.5", "--out", str(tmp_path),
                       "--json")
    r = json.loads(out)
    # 1.5 s ends before the tail window [D + 3 s, end]: it ran its time, "poor"
    assert code == 0 and r["status"] == "poor" and r["stop_reason"]["kind"] == "time_limit"
    assert r["design"] == "robust" and r["robot_model_error"] == 0.05
    assert r["output_delay_s"] == 0.1 and r["output_delay_steps"] == 10
    assert r["plant"] == {"damping": True, "friction": [0.2, 0.1], "saturate": True,
                          "quantize_rad": 1e-4, "payload_kg": 0.0}
    assert r["switches"]["local_damping"] == 10.0 and r["switches"]["local_observer"] == 200.0
    assert r["model_options"]["damping"] is False  # the controller never models it
    assert r["plant_integrator"] == "velocity_implicit_euler"
    for key in ("max_abs_error_rad", "rms_error_rad", "peak_torque_Nm", "predictor",
                "delay_s", "model_error", "payload_kg", "noise_rad"):
        assert key in r


def test_impedance_baseline_from_the_cli(capsys, tmp_path):
    code, out, _ = run(capsys, "delay", "run", "--delay", "0.5", "--design", "impedance",
                       "--duration", "4", "--out", str(tmp_path), "--json")
    r = json.loads(out)
    assert code == 0 and r["status"] == "ok" and r["predictor"] == "none"
    assert r["max_abs_error_rad"] < 0.01
    assert not (tmp_path / "prediction_error.png").exists()


@pytest.mark.parametrize("bound,status", [(None, "ok"), ("1e-3", "poor")])
def test_ok_bound_decides_ok_or_poor(capsys, tmp_path, bound, status):
    """The delay-free loop keeps 2.0e-3 rad over [3 s, 6 s]: "ok" at the default 0.1 rad,
    "poor" with a 1e-3 rad bound; its figures do not depend on the bound."""
    code, out, _ = run(capsys, "delay", "run", "--delay", "0", "--predictor", "none",
                       "--out", str(tmp_path), "--json",
                       *([] if bound is None else ["--ok-bound", bound]))
    r = json.loads(out)
    assert code == 0 and r["status"] == status
    assert r["max_abs_error_rad"] == pytest.approx(2.0e-3, rel=0.05)
    assert (r["status_reason"] is None) == (status == "ok")
    assert r["stop_reason"]["kind"] == "time_limit"
    assert r["ok_bound_rad"] == (0.1 if bound is None else 1e-3)


def test_ok_bound_must_be_positive(capsys, tmp_path):
    code, _, err = run(capsys, "delay", "run", "--delay", "0", "--ok-bound", "-1",
                       "--out", str(tmp_path))
    assert code == 2 and "ok-bound" in err and "Traceback" not in err
