"""The figures of merit of one delayed run (the JSON keys of ``armlab delay run``), for
the diagram's runs and the compiled loop's alike (:class:`~armlab.simulation.delay.DelayRun`),
scored by :mod:`armlab.scoring.tracking`."""

from __future__ import annotations

import numpy as np

from armlab.simulation.delay import COMMAND_WATCH, ERROR_BOUND_RAD, DelayRun, plant_checks, plant_limits
from armlab.paths.pick_place import motion_of
from armlab.scoring.tracking import (
    DEFAULT_OK_BOUND_RAD,
    error_at_stop,
    score_tracking,
    stop_reason,
    tracking_status,
)

#: The tail error window: [D + SETTLE_S, end].
SETTLE_S = 3.0
#: The adaptive study's window: the last 2 s.
LAST_WINDOW_S = 2.0


def prediction_error(run: DelayRun, delay: float, period: float) -> dict | None:
    """max |P(t_k) - X(t_k + D)| over the run (q in rad, qd in rad/s)."""
    N = int(round(delay / period))
    n = run.q_des.shape[1]
    k = np.arange(run.prediction.shape[0])
    k = k[k + N < run.x.shape[0]]
    if not k.size:
        return None
    d = run.prediction[k] - run.x[k + N]
    return {"q_rad": float(np.abs(d[:, :n]).max()), "v_rad_s": float(np.abs(d[:, n:]).max())}


def plant_left_bounds_at(built, run: DelayRun,
                         error_bound: float = ERROR_BOUND_RAD) -> float | None:
    """When the logged plant state first left one of its bounds (not the controller's
    torque), or None if it never did."""
    if not run.t.size:
        return None
    for k, (t, x) in enumerate(zip(run.t, run.x)):
        if not np.all(np.isfinite(x)):
            return float(t)
        for _, f, bound in plant_checks(built, error_bound):
            if float(np.abs(f(t, x)).max()) > bound:
                return float(t)
    return None


def window_error(run: DelayRun, start: float) -> float | None:
    """max |q_des - q| over [start, end] of a run's log, rad (None if it ends before
    ``start``): a reference run scored over another run's window."""
    n = run.q_des.shape[1]
    return score_tracking(run.t, run.q_des - run.x[:, :n], tail_start=start,
                          whole_start=start)["tail_max_abs_rad"]


def metrics(run: DelayRun, built,
            ok_bound: float = DEFAULT_OK_BOUND_RAD) -> dict:
    """Figures of merit of one run, scored by
    :func:`~armlab.scoring.tracking.score_tracking`.

    With a start hold h (the path at rest at its start until h,
    :class:`~armlab.paths.pick_place.HeldPath`; h = 0 without one) the tail
    window is [h + D + :data:`SETTLE_S`, end], the same part of the motion as without a
    hold (``max_abs_error_rad``, rms, per joint); the whole run since the first torque
    arrival is [D, end] (``max_abs_error_since_arrival_rad``, per joint, and the
    settling time); the whole run after the hold is [max(h, D), end], once the motion
    has begun and a command can act (``max_abs_error_after_hold_rad``; with h = D^ = D
    the same window); a run that diverged before the tail reports
    ``error_window_reached = False`` and no tail errors. Every figure's window is in
    the record (``*_window_s``). ``status`` is ``"ok"`` only if the tail max |e| is within ``ok_bound`` rad
    (else ``"poor"``; ``"diverged"`` when a watch stopped it); ``stop_reason`` says what
    ended the run.
    """
    delay = built.config["delay_s"]
    hold = float(built.config.get("start_hold_s", 0.0))
    n = run.q_des.shape[1]
    err = run.q_des - run.x[:, :n]
    t = run.t
    start = hold + delay + SETTLE_S
    ok = run.outcome.status == "ok"
    whole = score_tracking(t, err, tail_start=start, whole_start=delay)
    after = score_tracking(t, err, tail_start=start, whole_start=max(hold, delay))
    # a stopped run has no tail figures, even if it stopped inside the tail window
    score = whole if ok else dict.fromkeys(whole)
    reached = bool(ok and score["tail_max_abs_rad"] is not None)
    out = {
        **_stop_record(run, built, err, score["tail_max_abs_rad"], ok_bound),
        "t_end_s": float(run.outcome.t_end),
        "error_window_s": [start, float(t[-1])] if reached else None,
        "error_window_reached": reached,
        "max_abs_error_rad": score["tail_max_abs_rad"], "rms_error_rad": score["tail_rms_rad"],
        "max_abs_error_per_joint_rad": score["tail_max_abs_per_joint_rad"],
        "max_abs_error_whole_run_rad": float(np.abs(err).max()) if err.size else None,
        "whole_run_window_s": [float(t[0]), float(t[-1])] if t.size else None,
        "start_hold_s": hold,
        "motion_window_s": [hold, hold + float(motion_of(built.handles.path).duration)],
        "after_hold_window_s": after["whole_window_s"],
        "max_abs_error_after_hold_rad": after["whole_max_abs_rad"],
        "max_abs_error_after_hold_per_joint_rad": after["whole_max_abs_per_joint_rad"],
        "since_arrival_window_s": whole["whole_window_s"],
        "max_abs_error_since_arrival_rad": whole["whole_max_abs_rad"],
        "max_abs_error_since_arrival_per_joint_rad": whole["whole_max_abs_per_joint_rad"],
        "settling_time_s": whole["settling_time_s"], "settled": whole["settled"],
        "settling_threshold_rad": whole["settling_threshold_rad"],
        "peak_torque_Nm": (np.abs(run.applied).max(axis=0).tolist()
                           if run.applied.size else None),
        "peak_torque_time_s": (float(run.t_hold[np.abs(run.applied).max(axis=1).argmax()])
                               if run.applied.size else None),
        "first_torque_arrival_s": float(delay),
        "wall_s": float(run.wall_s),
        **_last_window(t, err, ok),
    }
    if run.applied.size:
        effort = plant_limits(built)[2]
        out["peak_over_effort_limit"] = bool(np.any(np.abs(run.applied).max(axis=0) > effort))
    if run.prediction.size and delay > 0:
        out["max_prediction_error"] = prediction_error(run, delay, built.config["period_s"])
    return out


def _stop_record(run: DelayRun, built, err, tail_max, ok_bound: float) -> dict:
    """How the run ended: its status against ``ok_bound`` (:func:`tracking_status`),
    when and why a watch stopped it, and when the plant's state first left its bounds
    (:func:`plant_left_bounds_at`)."""
    ok = run.outcome.status == "ok"
    status, why = tracking_status(run.outcome.status, tail_max, ok_bound)
    left = None if ok else plant_left_bounds_at(built, run)
    if left is None and not ok and run.outcome.watch not in (None, COMMAND_WATCH):
        # a plant watch fired between two logged samples, both within the bounds
        left = float(run.outcome.t_end)
    return {
        "status": status, "status_reason": why, "ok_bound_rad": float(ok_bound),
        "diverged_at_s": None if ok else float(run.outcome.t_end),
        "divergence_reason": run.outcome.reason,
        "stop_reason": stop_reason(run.outcome, command_watches=(COMMAND_WATCH,),
                                   plant_left_bounds_at_s=left,
                                   plant_error_at_stop_rad=error_at_stop(err)),
        "plant_left_bounds_at_s": left}


def _last_window(t, err, ok: bool) -> dict:
    """max |e| over the last :data:`LAST_WINDOW_S` of a run that completed, and the
    window (None for a stopped run)."""
    last = t >= t[-1] - LAST_WINDOW_S - 1e-9 if t.size else t
    return {"max_abs_error_last_2s_rad": (float(np.abs(err[last]).max())
                                          if ok and t.size else None),
            "last_2s_window_s": ([float(t[last][0]), float(t[-1])] if ok and t.size
                                 else None)}
