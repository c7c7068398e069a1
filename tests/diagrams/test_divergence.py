"""Known unstable cases end as results: status "diverged", its time, and little wall time."""

import json

from armlab.cli import main
from armlab.diagrams.balsi_cases import make_case
from armlab.experiments.balsi_run import run_case

BAD_GUESS = (0.2, 0.03, 2.0, 0.0)  # seed coordinates; inertia estimate far from the truth


def test_two_link_without_identifier_diverges_fast():
    case = make_case("regulation", duration=10.0, theta0=None)
    stable = run_case(case, "balsi")
    from armlab.diagrams.balsi_cases import lumped_from_seed
    bad = make_case("regulation", duration=10.0, theta0=tuple(lumped_from_seed(BAD_GUESS)))
    unstable = run_case(bad, "none")
    assert stable.summary["status"] == "ok"
    assert unstable.summary["status"] == "diverged"
    assert 0.0 < unstable.summary["t_end_s"] < 10.0
    assert unstable.summary["divergence_reason"]
    assert unstable.summary["wall_s"] <= 2.0 * stable.summary["wall_s"] + 0.5


def test_diverged_cli_run_is_a_result_with_files(tmp_path, capsys):
    out = tmp_path / "out"
    code = main(["balsi", "run", "--case", "regulation", "--identifier", "none",
                 "--theta0-seed", ",".join(map(str, BAD_GUESS)), "--duration", "5",
                 "--out", str(out), "--json"])
    summary = json.loads(capsys.readouterr().out)
    assert code == 0 and summary["status"] == "diverged"
    assert summary["t_end_s"] < 5.0
    assert (out / "balsi_regulation_none.json").exists()
    assert list(out.glob("*.png"))


def test_uncompensated_delay_diverges_fast_and_writes_files(tmp_path, capsys):
    """The seed's unstable case, D = 0.02 s without predictor, with gains of 30 1/s
    (at our default 5 1/s the loop tolerates 0.13 s; see the delay margin)."""
    runs = {}
    for d in ("0.01", "0.02"):
        out = tmp_path / d
        code = main(["delay", "run", "--delay", d, "--predictor", "none", "--alpha", "30",
                     "--beta", "30", "--out", str(out), "--json"])
        runs[d] = json.loads(capsys.readouterr().out)
        assert code == 0
        assert (out / "run.json").exists() and (out / "joint_paths.png").exists()
    assert runs["0.01"]["status"] == "ok"
    bad = runs["0.02"]
    assert bad["status"] == "diverged" and 0 < bad["diverged_at_s"] < 6.0
    assert bad["wall_s"] <= 2.0 * runs["0.01"]["wall_s"] + 0.5
