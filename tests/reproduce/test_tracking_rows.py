"""The report's tracking rows: same-window ratios, whole-run figures beside the tail,
and statuses shown as they are ("poor" is not "ok", a stop says what stopped)."""

import numpy as np
import pytest

from armlab.simulation.delay import DelayRun
from armlab.reproduce import delay as rep_delay
from armlab.reproduce import robust_delay as rep_robust


def _log(level_after_4s: float, n: int = 2):
    """A run's log: error 0.2 rad until t = 1, 0.01 until 4 s, then ``level_after_4s``."""
    t = np.arange(601) * 0.01
    e = np.where(t < 1.0, 0.2, np.where(t < 4.0 - 1e-9, 0.01, level_after_4s))
    q_des = np.zeros((t.size, n))
    x = np.column_stack([-e[:, None] * np.ones((1, n)), np.zeros((t.size, n))])
    z = np.zeros((0, n))
    return DelayRun(None, t, x, q_des, np.zeros(0), z, z, z, 0.0)


class _Result:
    def __init__(self, record, run=None):
        self.record, self.run = record, run


def _record(status="ok", tail=2e-3, since=0.25, start=4.0):
    return {"status": status, "status_reason": "tail max |e| 0.2 rad > ok bound 0.1 rad"
            if status == "poor" else None, "max_abs_error_rad": tail,
            "max_abs_error_since_arrival_rad": since, "error_window_s": [start, 6.0],
            "diverged_at_s": None, "stop_reason": {"kind": "time_limit"}}


@pytest.mark.parametrize("tail,expected", [(2e-3, "2.00"), (3e-3, "3.00")])
def test_ratio_row_divides_by_the_reference_over_the_same_window(tail, expected):
    # the reference is 0.01 rad over [3, 6] s but 1e-3 over [4, 6] s: only the latter
    # is the delayed run's window
    free = _Result({"max_abs_error_since_arrival_rad": 0.2}, _log(1e-3))
    row = rep_robust._ratio_row("x", _Result(_record(tail=tail)), free, "cmd", "-")
    assert row.ours.startswith(f"{expected} over [4, 6] s")
    assert "whole runs 0.250 rad over [D, 6 s] vs 0.200 rad" in row.ours


@pytest.mark.parametrize("fmt", [rep_robust._e, rep_delay._status])
def test_status_text_shows_the_whole_run_and_says_poor(fmt):
    ok, poor = fmt(_record()), fmt(_record("poor", tail=0.2))
    assert "0.250" in ok or "2.50e-01" in ok
    assert "poor" in poor and "poor" not in ok
    div = dict(_record("diverged", tail=None), diverged_at_s=1.96,
               stop_reason={"kind": "command_not_finite"})
    assert fmt(div) == "diverged at 1.96 s (command_not_finite)"


def test_box_text_counts_poor_points():
    s = {"diverged": 0, "poor": 3, "worst_rad": 0.132, "worst_S0_W1_rad": 0.081,
         "worst_since_arrival_rad": 0.4, "worst_since_arrival_S0_W1_rad": 0.38}
    text = rep_robust._box_text(s)
    assert "worst 0.132 rad" in text and "whole run after arrival 0.400" in text
    assert "3 poor" in text
    assert rep_robust._box_text(dict(s, diverged=2)) == "2 point(s) diverged"


def test_adaptive_rows_show_poor_and_the_whole_run():
    from armlab.reproduce import adaptive_delay as rep_adaptive

    r = dict(_record("poor", tail=0.45), max_abs_error_last_2s_rad=0.4536)
    assert rep_adaptive._e(r) == ("poor: last 2 s max |e| 0.4536 rad (whole run after "
                                  "arrival 0.250)")
    div = dict(r, status="diverged", diverged_at_s=1.42,
               stop_reason={"kind": "plant_left_bounds"})
    assert rep_adaptive._e(div) == "diverged at 1.42 s (plant_left_bounds)"
