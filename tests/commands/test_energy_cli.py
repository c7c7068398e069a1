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
