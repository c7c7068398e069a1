"""Scoring a tracking-error log, one way for every experiment (delay loop, BaLSI).

:func:`score_tracking` reads a log of joint-angle errors e(t_k) = q_des - q (rad) and
returns, side by side:

* the **tail** figures: max |e| and rms over [tail_start, end], overall and per joint
  (what a converged loop holds);
* the **whole-run** figures: max |e| over [whole_start, end], overall and per joint (for
  the delay loop whole_start = D, the first torque arrival; for BaLSI t = 0): the
  transient a tail window hides;
* the **settling time**: the last time max_j |e_j| exceeded :data:`SETTLE_THRESHOLD_RAD`
  in the whole-run window.

:func:`tracking_status` turns a simulation's outcome and the tail figure into the
status of a run: ``"diverged"`` (a watch stopped it), ``"poor"`` (it ran to the end
but its tail error is above the ok bound, or it never reached its tail window) or
``"ok"`` (it tracks). :func:`stop_reason` says what stopped a run.

Non-finite samples (a blow-up logged before the watch stopped the run) are left out of
the maxima (JSON has no infinity) and reported as ``first_nonfinite_s``; for settling
they count as above the threshold.
"""

from __future__ import annotations

import numpy as np

#: The default ok bound on the tail max |e|, rad: 0.1 rad at a 1 m reach (Baxter's
#: arm, the two-link arm's links) puts the hand 10 cm off its path, more than a
#: gripper's opening: beyond it the arm does not do the task, whatever its stability.
#: It is also the loosest bound the robust-delay study sets (with payload).
DEFAULT_OK_BOUND_RAD = 0.1
#: Settled: max_j |e_j| at or below this, rad. 0.01 rad is 1 cm at a 1 m reach, a
#: pick-and-place tolerance, and 5x the exact-model delay loop's sampling floor
#: (2e-3 rad), so a loop that converges does settle.
SETTLE_THRESHOLD_RAD = 0.01
#: Slack on window edges, s (sample times are sums of periods).
_EDGE = 1e-9


def _window_figures(t, e, mask) -> dict:
    """max |e| (overall and per joint) and rms of the finite samples under ``mask``."""
    rows = e[mask]
    finite = np.all(np.isfinite(rows), axis=1)
    rows = rows[finite]
    if not rows.size:
        return {"window_s": None, "max": None, "per_joint": None, "rms": None}
    a = np.abs(rows)
    return {"window_s": [float(t[mask][0]), float(t[mask][-1])], "max": float(a.max()),
            "per_joint": a.max(axis=0).tolist(), "rms": float(np.sqrt(np.mean(rows ** 2)))}


def settling_time(t, e, threshold: float = SETTLE_THRESHOLD_RAD, start: float = 0.0,
                  edge: float = _EDGE):
    """The last time in [start, end] at which max_j |e_j| > ``threshold`` (a non-finite
    sample counts as above), or ``start`` if it never was; None for an empty window.

    ``settled`` in :func:`score_tracking` says whether the last sample is within
    ``threshold`` (a settling time equal to the end means it never settled).
    """
    t, e = np.asarray(t, float), np.asarray(e, float)
    mask = t >= start - edge
    if not mask.any():
        return None
    a = np.abs(e[mask])
    above = ~np.all(np.isfinite(a), axis=1) | (np.nan_to_num(a, nan=np.inf).max(axis=1)
                                                > threshold)
    idx = np.flatnonzero(above)
    return float(t[mask][idx[-1]]) if idx.size else float(t[mask][0])


def score_tracking(t, e, *, tail_start: float, whole_start: float = 0.0,
                   threshold: float = SETTLE_THRESHOLD_RAD, edge: float = _EDGE) -> dict:
    """Tail, whole-run and settling figures of a joint-error log (module docstring).

    Args:
        t: sample times, s, shape (K,).
        e: joint-angle errors q_des - q, rad, shape (K, n).
        tail_start: start of the tail window, s (the window ends at the last sample).
        whole_start: start of the whole-run window, s.
        threshold: the settling threshold, rad.
        edge: slack on the window starts, s (a sample within ``edge`` before a start
            is in the window).

    Returns:
        ``tail_window_s``, ``tail_max_abs_rad``, ``tail_rms_rad``,
        ``tail_max_abs_per_joint_rad``, ``whole_window_s``, ``whole_max_abs_rad``,
        ``whole_max_abs_per_joint_rad``, ``settling_time_s``, ``settled``,
        ``settling_threshold_rad``, ``first_nonfinite_s``; windows with no finite sample
        (an empty log, a run stopped before the window) give None.
    """
    t = np.asarray(t, float).reshape(-1)
    e = np.asarray(e, float)
    e = e.reshape(t.size, e.shape[-1] if e.ndim > 1 else -1)
    tail = _window_figures(t, e, t >= tail_start - edge)
    whole = _window_figures(t, e, t >= whole_start - edge)
    bad = np.flatnonzero(~np.all(np.isfinite(e), axis=1))
    last_ok = bool(t.size and np.all(np.abs(e[-1]) <= threshold))
    return {"tail_window_s": tail["window_s"], "tail_max_abs_rad": tail["max"],
            "tail_rms_rad": tail["rms"], "tail_max_abs_per_joint_rad": tail["per_joint"],
            "whole_window_s": whole["window_s"], "whole_max_abs_rad": whole["max"],
            "whole_max_abs_per_joint_rad": whole["per_joint"],
            "settling_time_s": settling_time(t, e, threshold, whole_start, edge),
            "settled": last_ok, "settling_threshold_rad": float(threshold),
            "first_nonfinite_s": float(t[bad[0]]) if bad.size else None}


def tracking_status(sim_status: str, tail_max: float | None,
                    ok_bound: float = DEFAULT_OK_BOUND_RAD) -> tuple[str, str | None]:
    """(status, why) of a run: ``"diverged"`` if the simulation was stopped, ``"poor"``
    if its tail max |e| is missing (the run ended before its tail window) or above
    ``ok_bound`` rad, else ``"ok"``; ``why`` is a sentence for ``"poor"``."""
    if sim_status != "ok":
        return "diverged", None
    if tail_max is None:
        return "poor", "the run ended before its tail window: no tail error to judge"
    if not tail_max <= ok_bound:
        return "poor", f"tail max |e| {tail_max:.3g} rad > ok bound {ok_bound:g} rad"
    return "ok", None


def stop_reason(outcome, *, command_watches=(), plant_left_bounds_at_s=None,
                plant_error_at_stop_rad=None) -> dict:
    """What ended a run, from its :class:`~armlab.simulation.simulate.SimulationOutcome`.

    ``kind`` is ``"time_limit"`` (it ran its duration), ``"command_not_finite"`` /
    ``"command_out_of_bounds"`` (a watch in ``command_watches``, the controller's
    output, fired first: a blow-up of the controller, e.g. its roll-out, whatever the
    plant did), ``"plant_not_finite"`` / ``"plant_left_bounds"`` (a plant watch fired;
    ``bound`` names it) or ``"integrator_failure"``. ``t_s`` is the stop time,
    ``plant_left_bounds_at_s`` when the logged plant state first left its bounds (None:
    never) and ``plant_error_at_stop_rad`` the plant's max |e| at the last finite sample.
    """
    watch, finite = outcome.watch, outcome.finite
    if outcome.status == "ok":
        kind = "time_limit"
    elif watch is None:
        kind = "integrator_failure"
    elif watch in command_watches:
        kind = "command_not_finite" if not finite else "command_out_of_bounds"
    else:
        kind = "plant_not_finite" if not finite else "plant_left_bounds"
    return {"kind": kind, "t_s": float(outcome.t_end),
            "bound": watch if kind == "plant_left_bounds" else None,
            "plant_left_bounds_at_s": plant_left_bounds_at_s,
            "plant_error_at_stop_rad": plant_error_at_stop_rad}


def error_at_stop(e) -> float | None:
    """max_j |e_j| at the last finite sample of an error log (None if there is none)."""
    e = np.asarray(e, float)
    if not e.size:
        return None
    finite = np.flatnonzero(np.all(np.isfinite(e), axis=1))
    return float(np.abs(e[finite[-1]]).max()) if finite.size else None
