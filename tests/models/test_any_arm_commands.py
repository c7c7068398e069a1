"""Commands on an arm whose URDF writes effort and velocity limits of 0 (what CAD
exporters write for "unspecified", as example-robot-data's continuous double
pendulum does): verify, delay and BaLSI all run, and BaLSI needs no --arm."""

import json
from pathlib import Path

import pytest

from armlab.cli import main

ARM = str(Path(__file__).resolve().parents[1] / "data" / "zero_effort_arm.urdf")


def _json(capsys) -> dict:
    out, err = capsys.readouterr()
    assert "Traceback" not in err
    return json.loads(out)


def test_model_verify_runs_on_a_zero_effort_arm(capsys):
    assert main(["model", "verify", "--urdf", ARM, "--samples", "20", "--json"]) == 0
    r = _json(capsys)
    assert r["arm"] == "zero_effort_arm" and r["chain"]["dof"] == 2
    assert r["max_rel_err_drake_vs_pinocchio"] <= 1e-9


def test_delay_run_runs_on_a_zero_effort_arm(tmp_path, capsys):
    code = main(["delay", "run", "--delay", "0.1", "--duration", "4", "--urdf", ARM,
                 "--out", str(tmp_path / "d"), "--json"])
    r = _json(capsys)
    assert code == 0 and r["status"] == "ok", r.get("divergence_reason")
    assert "spring" not in r["model_options"] and r["arm"]["dof"] == 2


@pytest.mark.parametrize("extra", [[], ["--arm", "baxter"]])
def test_balsi_arm_case_takes_urdf_without_arm(tmp_path, capsys, extra):
    code = main(["balsi", "run", "--case", "pick-place", "--urdf", ARM, *extra,
                 "--out", str(tmp_path / "b"), "--json"])
    r = _json(capsys)
    assert code == 0 and r["arm"] == "zero_effort_arm" and r["status"] == "ok"
