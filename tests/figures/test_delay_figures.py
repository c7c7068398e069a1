"""The delayed loop's figures say what the run did: a run stopped by a watch ends in a
marked cross with its time, every panel that carries the time axis has tick labels."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from armlab.figures import delay as figs


def _run(status: str, n: int = 7, k: int = 50):
    t = np.linspace(0.0, 1.5, k)
    x = np.zeros((k, 2 * n))
    x[:, :n] = np.sin(t)[:, None] * np.arange(1, n + 1)
    return SimpleNamespace(t=t, x=x, q_des=x[:, :n] * 0.9, t_hold=t, applied=x[:, :n],
                           prediction=x.copy(), outcome=SimpleNamespace(status=status))


@pytest.fixture
def captured(monkeypatch):
    figures = []

    def keep(fig, path, **kwargs):
        figures.append(fig)
        return path

    monkeypatch.setattr(figs, "atomic_savefig", keep)
    return figures


def _crosses(fig):
    return [ln for ax in fig.axes for ln in ax.get_lines() if ln.get_marker() == "x"]


@pytest.mark.parametrize("status, marked", [("diverged", True), ("ok", False)])
@pytest.mark.parametrize("plot", ["joint_paths", "torques"])
def test_a_stopped_run_is_marked_where_it_stopped(tmp_path, captured, status, marked, plot):
    getattr(figs, plot)([("run", _run(status))], tmp_path / "f.png", "t")
    crosses = _crosses(captured[0])
    assert bool(crosses) is marked
    if marked:
        labels = [ln.get_label() for ln in crosses if not ln.get_label().startswith("_")]
        assert labels == ["diverged at 1.50 s"]


@pytest.mark.parametrize("n", [5, 6, 7])
def test_every_panel_above_an_empty_one_has_time_tick_labels(tmp_path, captured, n):
    figs.joint_paths([("run", _run("ok", n))], tmp_path / "f.png", "t")
    fig = captured[0]
    fig.canvas.draw()
    panels = fig.axes[:n]
    for i in (n - 2, n - 1):
        labels = [t.get_text() for t in panels[i].get_xticklabels() if t.get_visible()]
        assert any(labels), f"panel {i} has no time tick labels"
        assert panels[i].get_xlabel() == "t (s)"
