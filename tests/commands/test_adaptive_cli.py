"""``armlab model regressor`` and ``armlab balsi run --arm baxter``."""

import json
from pathlib import Path

import pytest

from armlab.cli import main

LAB6 = str(Path(__file__).resolve().parents[2] / "examples" / "data" / "lab6.urdf")


def _json(capsys, argv):
    code = main(argv + ["--json"])
    out = capsys.readouterr().out
    assert code == 0
    return json.loads(out)


@pytest.mark.parametrize("extra,parameters", [([], 70), (["--urdf", LAB6], 60),
                                              (["--urdf", LAB6, "--friction", "viscous"],
                                               66)])
def test_regressor_of_baxter_and_another_arm(capsys, extra, parameters):
    r = _json(capsys, ["model", "regressor", "--samples", "200"] + extra)
    assert r["samples"] == 200 and r["parameters"] == parameters
    assert 0 < r["base_parameters"] < r["parameters"]
    assert r["max_abs_residual"] <= 1e-9
    assert r["wall_s"] > 0


def test_balsi_on_the_seven_dof_arm_identifies_the_payload(capsys, tmp_path):
    r = _json(capsys, ["balsi", "run", "--arm", "baxter", "--case", "pick-place",
                       "--out", str(tmp_path)])
    assert r["status"] == "ok" and r["base_parameters"] == 43
    assert r["trigger_times_s"] and r["torque_prediction_rms_Nm"] < 0.01 * r["torque_rms_Nm"]
    assert (tmp_path / "balsi_baxter_pick-place_balsi.json").exists()


@pytest.mark.parametrize("argv,named", [
    (["balsi", "run", "--arm", "baxter", "--case", "regulation"], "'regulation'"),
    (["balsi", "run", "--arm", "baxter", "--case", "pick-place", "--payload", "-1"], "-1"),
    (["balsi", "run", "--case", "tracking", "--model-error", "0.2"], "--model-error"),
    (["model", "regressor", "--friction", "stiction"], "'stiction'"),
])
def test_bad_input(capsys, tmp_path, argv, named):
    code = main(argv + ["--out", str(tmp_path / "o")] if argv[0] == "balsi" else argv)
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and named in err[0], err
    assert not (tmp_path / "o").exists()
