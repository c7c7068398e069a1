"""The scripts under examples/ run (short durations) and draw their figures."""

import importlib.util
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def _load(name):
    spec = importlib.util.spec_from_file_location(f"example_{name}", EXAMPLES / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_every_example_is_tested():
    scripts = {p.stem for p in EXAMPLES.glob("*.py")}
    assert scripts == {name for name, _, _ in CASES}


CASES = [
    ("delayed_arm", ["--delay", "0.3", "--duration", "1.5"], "delayed_arm.png"),
    ("delayed_other_arm", ["--delay", "0.2", "--duration", "1.0"], "delayed_other_arm.png"),
    ("balsi_two_link", ["--duration", "3"], "balsi_two_link_regulation.png"),
    ("es_energy_map", ["--max-iterations", "300"], "es_energy_map.png"),
    ("figures_of_a_run", ["--duration", "1.5"], "delay/tracking_errors.png"),
]


@pytest.mark.parametrize("name,argv,figure", CASES, ids=[c[0] for c in CASES])
def test_example_runs_and_writes_its_figure(tmp_path, capsys, name, argv, figure):
    import matplotlib.pyplot as plt

    _load(name).main(argv + ["--out", str(tmp_path)])
    plt.close("all")  # the gallery script leaves its figures open for sphinx-gallery
    out = capsys.readouterr().out
    path = tmp_path / figure
    assert path.exists() and path.stat().st_size > 10_000
    assert str(path) in out


def test_the_other_arm_example_writes_a_replay_page(tmp_path, capsys):
    page = tmp_path / "replay.html"
    _load("delayed_other_arm").main(["--delay", "0.2", "--duration", "1.0", "--out",
                                     str(tmp_path), "--html", str(page)])
    assert str(page) in capsys.readouterr().out and page.stat().st_size > 100_000


def test_the_predictor_example_shows_the_difference(tmp_path):
    mod = _load("delayed_arm")
    _, with_predictor = mod.run("rollout", 0.3, 1.5)
    _, without = mod.run("none", 0.3, 1.5)
    assert abs(with_predictor).max() < abs(without).max()


def test_the_es_example_lowers_the_energy(tmp_path, capsys):
    _load("es_energy_map").main(["--max-iterations", "300", "--out", str(tmp_path)])
    energy = float(capsys.readouterr().out.split("E = ")[1].split()[0])
    assert energy < 38.7  # the nominal motion's 38.716 J
