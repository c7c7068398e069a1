"""``armlab balsi``: keys, files, and one-line errors with exit status 2 for bad input."""

import json
from pathlib import Path

import pytest

from armlab.cli import main
from armlab.commands import balsi as cmd

SIX_DOF = Path(__file__).resolve().parents[2] / "tests" / "data" / "six_dof_arm.urdf"

REQUIRED = ("case", "identifier", "status", "trigger_times_s", "switches", "theta_true",
            "theta_hat_final", "final_error_norm", "wall_s")


def test_choices_match_the_library():
    from armlab.controllers.balsi_update import LAWS
    from armlab.diagrams.balsi import IDENTIFIERS
    from armlab.diagrams.balsi_arm import IDENTIFIERS as ARM_IDENTIFIERS
    from armlab.diagrams.balsi_arm_cases import CASES as ARM_CASES
    from armlab.diagrams.balsi_cases import CASES

    assert cmd.CASES == CASES and cmd.ARM_CASES == ARM_CASES and cmd.LAWS == LAWS
    assert cmd.IDENTIFIER_CHOICES == ARM_IDENTIFIERS + ("all",)
    assert set(IDENTIFIERS) < set(ARM_IDENTIFIERS)


def test_cli_defaults_and_choices_equal_the_librarys():
    """Choices kept in the command modules (so that --help needs no Drake) are the
    library's."""
    from armlab.commands import energy, workspace
    from armlab.experiments.energy_optimize import ES_SCHEMES, METHODS
    from armlab.models import workspace as ws

    assert energy.METHODS == METHODS and energy.ES_SCHEMES == ES_SCHEMES
    assert workspace.DEFAULT_SAMPLES == ws.DEFAULT_SAMPLES
    assert workspace.DEFAULT_RESOLUTION == ws.DEFAULT_RESOLUTION


def test_short_run_writes_keys_and_files(tmp_path, capsys):
    assert main(["balsi", "run", "--case", "regulation", "--duration", "2", "--out",
                 str(tmp_path), "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    for key in REQUIRED:
        assert key in result
    assert result["case"] == "regulation" and result["identifier"] == "balsi"
    # 2 s do not regulate pi/2 rad away (the last 2 s are the whole run): "poor"
    assert result["status"] == "poor" and result["stop_reason"]["kind"] == "time_limit"
    assert len(result["trigger_times_s"]) == 1
    saved = json.loads((tmp_path / "balsi_regulation_balsi.json").read_text())
    assert saved["events"][0]["law"] == "4.20"
    for name in result["files"]:
        assert (tmp_path / name).stat().st_size > 0
    assert (tmp_path / "balsi_regulation_balsi_lyapunov.png").exists()


@pytest.mark.parametrize("bound,status", [(None, "poor"), ("2", "ok"), ("0.5", "poor")])
def test_ok_bound_decides_ok_or_poor(tmp_path, capsys, bound, status):
    """The two-link regulation over 1 s keeps 1.57 rad (its start, pi/2 away) in its
    last 2 s: "poor" at the default 0.1 rad and at 0.5 rad, "ok" with a 2 rad bound; the
    written JSON says the same as the printed one."""
    argv = ["balsi", "run", "--case", "regulation", "--duration", "1", "--no-figures",
            "--out", str(tmp_path), "--json"] + ([] if bound is None else ["--ok-bound", bound])
    assert main(argv) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["status"] == status
    assert result["tracking_error_last_2s_rad"] == pytest.approx(1.5707963, abs=1e-6)
    assert result["ok_bound_rad"] == (0.1 if bound is None else float(bound))
    saved = json.loads((tmp_path / "balsi_regulation_balsi.json").read_text())
    assert saved["status"] == status


def test_seed_regressor_is_reported_inexact(capsys):
    assert main(["balsi", "seed-regressor", "--samples", "50", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["exact"] is False
    assert result["max_residual_without_gravity_rad_s2"] < 1e-9


@pytest.mark.parametrize("argv, names", [
    (["--case", "sideways"], "sideways"),
    (["--case", "regulation", "--identifier", "gradient"], "gradient"),
    (["--case", "regulation", "--T", "0"], "T must be a positive"),
    (["--case", "regulation", "--T", "-5"], "-5"),
    (["--case", "regulation", "--V", "1,-2.5"], "V must be positive definite"),
    (["--case", "regulation", "--V", "1,2,3"], "V must have 2 weights"),
    (["--case", "tracking", "--a", "0,0.5"], "a must be positive definite"),
    (["--case", "regulation", "--theta0", "30,0.3,0.9,0.2"], "theta0[0] = 30.0 is outside"),
    (["--case", "regulation", "--theta0", "2,0.3,0.9"], "theta0 must have 4 entries"),
    (["--case", "regulation", "--theta-lower", "1,1,1"], "theta_lower must have 4 entries"),
    (["--case", "regulation", "--theta-lower", "3,0,0,0", "--theta-upper", "2,1,1,1"],
     "theta_lower[0]"),
    (["--case", "regulation", "--gamma", "-1"], "gamma"),
    (["--case", "regulation", "--alpha", "0"], "alpha"),
    (["--case", "regulation", "--duration", "0"], "duration"),
    (["--case", "regulation", "--law", "magic"], "magic"),
    # Baxter's 3 kg is beyond a smaller arm's Theta, whose payload follows its mass
    (["--case", "pick-place", "--urdf", str(SIX_DOF), "--payload", "3"],
     "payload 3 kg"),
])
def test_bad_input_is_one_line_exit_2_nothing_written(tmp_path, capsys, argv, names):
    out = tmp_path / "out"
    assert main(["balsi", "run", *argv, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("armlab: error:") and "\n" not in err
    assert names in err
    assert not out.exists()


def test_bench_reports_its_keys(capsys):
    assert main(["bench", "balsi", "--repeat", "1", "--duration", "2", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["update_ms"] > 0 and result["realtime_factor"] > 0
    assert result["benchmark"] == "balsi"
