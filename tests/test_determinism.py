"""Same seed, same bytes: result files do not depend on reruns, workers or load."""

import pytest

from armlab.cli import main


def _run(capsys, argv):
    code = main(argv)
    capsys.readouterr()
    assert code == 0, argv


def _bytes(folder, pattern="*.json"):
    return {p.name: p.read_bytes() for p in sorted(folder.glob(pattern))
            if not p.name.endswith(".timing.json")}


def test_ga_same_seed_same_bytes_for_reruns_and_workers(tmp_path, capsys):
    base = ["energy", "optimize", "--method", "ga", "--generations", "4", "--population", "16",
            "--seed", "3"]
    for name, extra in (("a", []), ("b", []), ("c", ["--workers", "2"])):
        _run(capsys, base + extra + ["--out", str(tmp_path / name)])
    a, b, c = (_bytes(tmp_path / n) for n in "abc")
    assert a and a == b == c
    assert _bytes(tmp_path / "a", "*.png") == _bytes(tmp_path / "b", "*.png")
    assert (tmp_path / "a" / "optimize_ga.timing.json").exists()
    _run(capsys, base[:-1] + ["4", "--out", str(tmp_path / "d")])
    assert _bytes(tmp_path / "d") != a


@pytest.mark.parametrize("method,samples,seeds", [("morris", "6", ("1", "1", "2")),
                                                  ("sobol", "16", ("0", "0", "1"))])
def test_sensitivity_sampling_is_seeded(tmp_path, capsys, method, samples, seeds):
    """Samples and confidence intervals alike (SALib's Sobol analysis left its bootstrap
    unseeded for seed 0, so its intervals changed from run to run)."""
    base = ["energy", "sensitivity", "--method", method, "--samples", samples]
    for name, seed in zip("abc", seeds):
        _run(capsys, base + ["--seed", seed, "--out", str(tmp_path / name)])
    assert _bytes(tmp_path / "a") == _bytes(tmp_path / "b")
    assert _bytes(tmp_path / "a") != _bytes(tmp_path / "c")


def test_measurement_noise_is_seeded(tmp_path, capsys):
    base = ["delay", "run", "--delay", "0.1", "--predictor", "rollout", "--duration", "1.5",
            "--noise", "1e-4"]
    for name, seed in (("a", "5"), ("b", "5"), ("c", "6")):
        _run(capsys, base + ["--seed", seed, "--out", str(tmp_path / name)])
    assert _bytes(tmp_path / "a") == _bytes(tmp_path / "b")
    assert _bytes(tmp_path / "a") != _bytes(tmp_path / "c")


def test_balsi_run_is_reproducible(tmp_path, capsys):
    base = ["balsi", "run", "--case", "regulation", "--duration", "3", "--no-figures"]
    for name in "ab":
        _run(capsys, base + ["--out", str(tmp_path / name)])
    assert _bytes(tmp_path / "a") == _bytes(tmp_path / "b")
    assert (tmp_path / "a" / "balsi_regulation_balsi.timing.json").exists()
