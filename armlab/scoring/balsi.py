"""The summary of a Chapter 4 run (two-link BaLSI, :mod:`armlab.diagrams.balsi`):
trigger times, switches, estimates, errors, settling (the keys of ``armlab balsi run``).

The joint-angle tracking figures (last 2 s and whole run, per joint, settling, status)
come from :mod:`armlab.scoring.tracking`, as the delay loop's.
"""

from __future__ import annotations

import numpy as np

from armlab.diagrams.balsi_cases import SEED_FIRST_TRIGGER_S
from armlab.scoring.tracking import (
    DEFAULT_OK_BOUND_RAD,
    error_at_stop,
    score_tracking,
    stop_reason,
    tracking_status,
)

#: A switch of the estimate: an event that moves it by more than this (infinity norm,
#: relative to 1 + |theta_hat|). Integration error alone moves it by ~1e-7 (tests).
SWITCH_RTOL = 1e-4
#: Settled: |E| (rad, rad/s) stays below this from the settle time on.
SETTLE_TOL = 1e-2
#: The tail window of a BaLSI run: its last 2 s.
LAST_WINDOW_S = 2.0


def count_switches(events, rtol: float = SWITCH_RTOL) -> int:
    """Events at which the estimate moved by more than ``rtol (1 + |theta|)`` (inf-norm)."""
    n = 0
    for ev in events:
        before, after = np.asarray(ev.theta_before), np.asarray(ev.theta_after)
        if np.max(np.abs(after - before)) > rtol * (1.0 + np.max(np.abs(before))):
            n += 1
    return n


def settle_time(t, err_norm, tol: float = SETTLE_TOL):
    """First time from which ``err_norm`` stays below ``tol`` to the end, or None."""
    above = np.flatnonzero(err_norm >= tol)
    if above.size == 0:
        return float(t[0])
    if above[-1] == len(t) - 1:
        return None
    return float(t[above[-1] + 1])


def tracking_summary(t, angle_error, outcome, command_watch: str,
                     ok_bound: float = DEFAULT_OK_BOUND_RAD) -> dict:
    """The tracking keys of a BaLSI summary (both arms), by
    :func:`~armlab.scoring.tracking.score_tracking`: the last
    :data:`LAST_WINDOW_S` s (tail) and the whole run from t = 0, overall and per joint;
    the angle settling time; ``status`` (``"ok"`` only if the tail max |e| is within
    ``ok_bound`` rad, else ``"poor"``, or ``"diverged"``) and ``stop_reason``."""
    last = float(t[-1]) if len(t) else 0.0
    # no slack on the window: the 7-DOF summary's last-2-s keys are t >= end - 2 s
    s = score_tracking(t, angle_error, tail_start=last - LAST_WINDOW_S, whole_start=0.0,
                       edge=0.0)
    ok = outcome.status == "ok"
    tail = s["tail_max_abs_rad"] if ok else None
    status, why = tracking_status(outcome.status, tail, ok_bound)
    return {
        "status": status, "status_reason": why, "ok_bound_rad": float(ok_bound),
        "stop_reason": stop_reason(outcome, command_watches=(command_watch,),
                                   plant_left_bounds_at_s=_plant_left(outcome, command_watch),
                                   plant_error_at_stop_rad=error_at_stop(angle_error)),
        "tail_window_s": s["tail_window_s"] if ok else None,
        "tracking_error_last_2s_per_joint_rad": s["tail_max_abs_per_joint_rad"] if ok else None,
        "max_abs_angle_error_per_joint_rad": s["whole_max_abs_per_joint_rad"],
        "angle_settling_time_s": s["settling_time_s"], "angle_settled": s["settled"],
        "angle_settling_threshold_rad": s["settling_threshold_rad"],
        "_score": s,
    }


def _plant_left(outcome, command_watch: str) -> float | None:
    """When the plant left its bounds: the stop, if a plant watch (rate, error) stopped
    the run; None otherwise (the joint-rate watch runs before the torque's, so a torque
    stop saw the rates within bounds; the 7-DOF arm's error bound, watched after the
    torque, was not checked then)."""
    if outcome.status == "ok" or outcome.watch in (None, command_watch):
        return None
    return float(outcome.t_end)


def rejudge(summary: dict, ok_bound: float) -> dict:
    """``summary`` with its status judged against ``ok_bound`` rad instead (the
    simulation's outcome is ``stop_reason``'s kind; the tail is the last 2 s)."""
    sim = "ok" if summary["stop_reason"]["kind"] == "time_limit" else "diverged"
    status, why = tracking_status(sim, summary.get("tracking_error_last_2s_rad"), ok_bound)
    return dict(summary, status=status, status_reason=why, ok_bound_rad=float(ok_bound))


def timing_record(outcome) -> dict:
    """How far a run got and how fast (the keys every BaLSI summary carries)."""
    return {"t_end_s": float(outcome.t_end), "divergence_reason": outcome.reason,
            "wall_s": float(outcome.wall_s),
            "realtime_factor": (float(outcome.t_end / outcome.wall_s) if outcome.wall_s > 0
                                else None)}


def events_record(events) -> dict:
    """The identifier's events (4.8)-(4.10): when, why, which update law, how long."""
    return {"trigger_times_s": [ev.time for ev in events],
            "trigger_reasons": [ev.reason for ev in events],
            "update_laws": [ev.law for ev in events],
            "update_ms": [ev.update_ms for ev in events]}


def summarize(case, identifier, outcome, t, E, torque, theta_hat, theta_final, theta_true,
              events) -> dict:
    err = np.linalg.norm(E, axis=1)
    e1 = np.linalg.norm(E[:, :2], axis=1)
    e2 = np.linalg.norm(E[:, 2:], axis=1)
    marks = [s for s in (1.0, 2.0, 5.0, 10.0, 15.0, 20.0) if t.size and s <= t[-1] + 1e-9]
    at = {f"{s:g}": float(np.interp(s, t, err)) for s in marks}
    track = tracking_summary(t, E[:, :2], outcome, "torque")
    score = track.pop("_score")
    summary = {
        "case": case.name,
        "identifier": identifier,
        "status": track.pop("status"),
        **timing_record(outcome),
        "p": int(theta_true.size),
        "theta_true": theta_true.tolist(),
        "theta_hat_0": list(case.theta0),
        "theta_hat_final": theta_final.tolist(),
        "theta_error_final": float(np.max(np.abs(theta_final - theta_true))),
        **events_record(events),
        "switches": count_switches(events) if identifier == "balsi" else None,
        "switch_rtol": SWITCH_RTOL,
        "final_error_norm": float(err[-1]) if err.size else None,
        "final_position_error_norm": float(e1[-1]) if e1.size else None,
        "final_rate_error_norm": float(e2[-1]) if e2.size else None,
        "error_norm_at_s": at,
        "max_error_norm": float(err.max()) if err.size else None,
        "settle_time_s": settle_time(t, err) if outcome.status == "ok" else None,
        "settle_tol": SETTLE_TOL,
        "tracking_error_last_2s_rad": (score["tail_max_abs_rad"]
                                       if outcome.status == "ok" else None),
        "max_abs_angle_error_rad": score["whole_max_abs_rad"],
        "torque_peak_nm": np.max(np.abs(torque), axis=0).tolist() if torque.size else None,
        "seed_first_trigger_s": SEED_FIRST_TRIGGER_S[case.name],
        "samples": int(t.size),
    }
    summary.update(track)
    return summary
