"""The armlab command: JSON outputs, files, and one-line errors with exit status 2."""

import json
import shutil
import subprocess
import sys

import pytest

from armlab.cli import main


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_model_json(capsys):
    code, out, _ = run(capsys, "model", "--json")
    info = json.loads(out)
    assert code == 0
    assert [j["name"] for j in info["joints"]][:2] == ["right_s0", "right_s1"]
    assert info["num_actuators"] == 7 and info["spring"] is True
    assert info["total_mass_kg"] == pytest.approx(19.51957, abs=1e-9)
    assert min(info["damping_time_constants_s"]) < 0.01  # faster than the 10 ms period


def test_model_switches(capsys):
    code, out, _ = run(capsys, "model", "--arm", "left", "--hand", "--no-spring", "--json")
    info = json.loads(out)
    assert info["spring"] is False and info["hand"] is True
    assert info["total_mass_kg"] == pytest.approx(19.51957 + 0.19125, abs=1e-9)


def test_model_verify_json(capsys, tmp_path):
    code, out, _ = run(capsys, "model", "verify", "--samples", "15", "--json", "--out", str(tmp_path))
    r = json.loads(out)
    assert code == 0
    for key in ("max_rel_err_drake_vs_lagrange", "max_rel_err_drake_vs_pinocchio"):
        assert r[key] <= 1e-9
    assert r["samples"] == 15 and r["max_skew_residual"] < 1e-10
    assert r["dh_max_position_err_m"] < 1e-4
    assert len(r["dh_joint_offsets_rad"]) == 7
    assert len(r["seed_table_discrepancies"]) == 26
    assert json.loads((tmp_path / "verify.json").read_text())["samples"] == 15


def test_model_terms(capsys):
    code, out, _ = run(capsys, "model", "terms", "--q", "0,0,0,0,0,0,0", "--json")
    r = json.loads(out)
    assert code == 0 and len(r["mass_matrix"]) == 7
    assert r["holding_torque"][1] == pytest.approx(r["gravity"][1], rel=1e-12)


def test_workspace_writes_figure_and_volumes(capsys, tmp_path):
    out_dir = tmp_path / "ws"
    code, out, _ = run(capsys, "workspace", "--samples", "20000", "--resolution", "0.1",
                       "--out", str(out_dir), "--json")
    r = json.loads(out)
    assert code == 0
    for key in ("volume_left_m3", "volume_right_m3", "volume_common_m3", "resolution_m", "samples"):
        assert key in r
    assert (out_dir / "workspace.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert json.loads((out_dir / "workspace.json").read_text())["volume_common_m3"] == r["volume_common_m3"]
    # no temp files left (.armlab holds the record of which run the folder holds)
    assert not [p for p in out_dir.iterdir() if p.name.startswith(".") and p.name != ".armlab"]


def test_workspace_is_deterministic(capsys, tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    for d in (a, b):
        run(capsys, "workspace", "--samples", "5000", "--seed", "3", "--out", str(d))
    assert (a / "workspace.json").read_bytes() == (b / "workspace.json").read_bytes()
    assert (a / "workspace.png").read_bytes() == (b / "workspace.png").read_bytes()


BAD = [
    (["model", "--arm", "middle"], "middle"),
    (["model", "verify", "--samples", "0"], "'0'"),
    (["model", "verify", "--samples", "-3"], "'-3'"),
    (["model", "verify", "--samples", "ten"], "'ten'"),
    (["model", "verify", "--seed", "-1"], "'-1'"),
    (["model", "verify", "--urdf", "/no/such/baxter.urdf"], "/no/such/baxter.urdf"),
    (["model", "--gravity", "nan"], "'nan'"),
    (["model", "--gravity", "-9.81"], "'-9.81'"),
    (["model", "terms", "--q", "0,0,0"], "7 entries, got 3"),
    (["model", "terms", "--q", "0,0,0,nan,0,0,0"], "--q[3] is nan"),
    (["model", "terms", "--q", "0,0,0,0,0,0,inf"], "--q[6] is inf"),
    (["model", "terms", "--q", "0,a,0,0,0,0,0"], "'0,a,0,0,0,0,0'"),
    (["model", "terms", "--q", "0,0,0,0,0,0,0", "--v", "1,2"], "7 entries, got 2"),
    (["workspace", "--samples", "0"], "'0'"),
    (["workspace", "--resolution", "-0.1"], "'-0.1'"),
    (["workspace", "--resolution", "inf"], "'inf'"),
    (["nosuchcommand"], "nosuchcommand"),
]


@pytest.mark.parametrize("argv,named", BAD, ids=[" ".join(a) for a, _ in BAD])
def test_bad_input_is_one_line_exit_2(capsys, tmp_path, argv, named):
    out_dir = tmp_path / "out"
    code, out, err = run(capsys, *argv, "--out", str(out_dir)) if argv[0] == "workspace" \
        else run(capsys, *argv)
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("armlab: error:")
    assert named in lines[0]
    assert "Traceback" not in err and out == ""
    assert not out_dir.exists()


def test_console_script_bad_input_has_no_traceback(tmp_path):
    exe = shutil.which("armlab")
    cmd = [exe] if exe else [sys.executable, "-m", "armlab.cli"]
    proc = subprocess.run(cmd + ["model", "--arm", "middle"], capture_output=True, text=True)
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr


def test_bench_dynamics_json(capsys):
    code, out, _ = run(capsys, "bench", "dynamics", "--json")
    r = json.loads(out)
    assert code == 0 and r["benchmark"] == "dynamics"
    assert 0 < r["pinocchio_mass_matrix_us"] < 1e4


@pytest.mark.parametrize("argv,says", [
    (["delay", "run", "--dealy", "1.0"], "unrecognized argument --dealy (did you mean --delay?)"),
    (["balsi", "run", "--identifer", "all"], "did you mean --identifier?"),
    (["delay", "run", "--delay", "1", "--zzzz", "3"], "unrecognized arguments: --zzzz"),
])
def test_a_misspelt_flag_is_named_with_the_closest_one(capsys, argv, says):
    """Not "--delay is required": the flag the user typed, and the one they meant."""
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and says in err[0]


def test_help_has_no_markup(capsys):
    with pytest.raises(SystemExit):
        main(["--help"])
    out = capsys.readouterr().out
    assert "``" not in out and "delay-compensating" in out


def test_a_closed_pipe_is_not_a_traceback():
    import subprocess
    import sys

    proc = subprocess.run(f"{sys.executable} -m armlab model --json | head -c 1",
                          shell=True, capture_output=True, text=True, timeout=120)
    assert "Traceback" not in proc.stderr and "BrokenPipe" not in proc.stderr


def test_a_bad_delay_names_the_delay_not_the_assumed_delay_it_defaults(capsys, tmp_path):
    assert main(["delay", "run", "--delay", "-1", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "error: delay must be >= 0 s, got -1" in err and "assumed" not in err
