"""The summary of a BaLSI run on any serial arm (:mod:`armlab.diagrams.balsi_arm`): the
two-link keys (:mod:`armlab.scoring.balsi`) plus the base parameters, the torque
prediction on held-out states (:mod:`armlab.scoring.torque_prediction`), the
identifier's completeness, and the tables of a comparison and of one run's events."""

from __future__ import annotations

import math

import numpy as np

from armlab.controllers.balsi_chain import determined
from armlab.diagrams.balsi_arm import LAST_WINDOW_S
from armlab.scoring.balsi import (
    SETTLE_TOL,
    SWITCH_RTOL,
    count_switches,
    events_record,
    settle_time,
    timing_record,
    tracking_summary,
)
from armlab.scoring.torque_prediction import (
    HELD_OUT_SAMPLES,
    TorqueTruth,
    held_out_states,
    prediction_metrics,
)


def summarize(case, built, identifier, outcome, t, state, desired, torque, theta_final,
              events) -> dict:
    model = built.handles.model
    beta_true, beta0 = built.handles.beta_true, built.handles.beta0
    n = built.handles.dynamics.n
    E = state - desired[:, :2 * n]
    err = np.linalg.norm(E, axis=1)
    e1 = np.abs(E[:, :n]).max(axis=1) if E.size else np.zeros(0)
    marks = [s for s in (1.0, 2.0, 4.0, 6.0, 8.0) if t.size and s <= t[-1] + 1e-9]
    truth = TorqueTruth(built.plant, model)
    path_states, random_states = held_out_states(built.handles.path, model, case.seed)
    after = [np.asarray(ev.theta_after) for ev in events]
    pred = prediction_metrics(model, truth, path_states, theta_final, beta0, after)
    rand = prediction_metrics(model, truth, random_states, theta_final, beta0)
    last = t[-1] if t.size else 0.0
    window = t >= last - LAST_WINDOW_S
    track = tracking_summary(t, E[:, :n], outcome, "torque (N m)")
    track.pop("_score")
    return track | {
        "case": case.name, "identifier": identifier,
        "arm": built.handles.dynamics.chain.preset or built.handles.dynamics.chain.label,
        "status": track["status"], **timing_record(outcome),
        "p": model.p, "base_parameters": model.p,
        "theta_true": beta_true.tolist(), "theta_hat_0": beta0.tolist(),
        "theta_hat_final": theta_final.tolist(),
        "theta_error_final": float(np.max(np.abs(theta_final - beta_true))),
        **events_record(events),
        "update_ranks": [ev.rank for ev in events],
        "switches": count_switches(events, SWITCH_RTOL) if identifier == "balsi" else None,
        "switch_rtol": SWITCH_RTOL,
        "final_error_norm": float(err[-1]) if err.size else None,
        "final_position_error_norm": float(np.linalg.norm(E[-1, :n])) if err.size else None,
        "final_rate_error_norm": float(np.linalg.norm(E[-1, n:])) if err.size else None,
        "error_norm_at_s": {f"{s:g}": float(np.interp(s, t, err)) for s in marks},
        "max_error_norm": float(err.max()) if err.size else None,
        "max_abs_angle_error_rad": float(e1.max()) if e1.size else None,
        "tracking_error_last_2s_rad": float(e1[window].max()) if e1.size else None,
        "tracking_error_rms_last_2s_rad": float(np.sqrt(np.mean(E[window, :n] ** 2)))
        if e1.size else None,
        "settle_time_s": settle_time(t, err, SETTLE_TOL) if outcome.status == "ok" else None,
        "settle_tol": SETTLE_TOL,
        "torque_peak_nm": np.max(np.abs(torque), axis=0).tolist() if torque.size else None,
        "seed_first_trigger_s": None,
        "samples": int(t.size),
        **pred,
        "torque_prediction_rms_random_Nm": rand["torque_prediction_rms_Nm"],
        "torque_prediction_rel_random": rand["torque_prediction_rel"],
        "torque_rms_random_Nm": rand["torque_rms_Nm"],
        "update_statuses": [ev.status for ev in events],
        "determined_parameters": [determined(ev) for ev in events],
        **completeness(events, pred["torque_prediction_rel_after_event"]),
        "held_out": f"{HELD_OUT_SAMPLES} desired-path states at random times (seed "
                    f"{case.seed}); *_random: {HELD_OUT_SAMPLES} random states of the joint box",
        "payload": case.payload.describe(), "model_error": case.model_error,
    }


def completeness(events, rel_after) -> dict:
    """The identifier's own bound per event (None: no bound, or one not below the
    predicted torque), its completeness flags, and the first complete event with the
    truth-based prediction there (armlab.controllers.balsi_chain)."""
    bounds = [getattr(ev, "predicted_bound_rel", None) for ev in events]
    flags = [bool(getattr(ev, "complete", False)) for ev in events]
    first = flags.index(True) if True in flags else None
    return {"predicted_bound_rel": [b if b is not None and math.isfinite(b) else None
                                    for b in bounds],
            "complete": flags,
            "first_complete_event": None if first is None else first + 1,
            "first_complete_event_s": None if first is None else events[first].time,
            "torque_prediction_rel_after_first_complete":
                None if first is None else rel_after[first]}


TABLE_KEYS = ("status", "t_end_s", "trigger_times_s", "switches", "torque_prediction_rel",
              "torque_prediction_rms_Nm", "identified_torque_rms_Nm", "tracking_error_last_2s_rad", "max_abs_angle_error_rad",
              "realtime_factor")


def comparison_table(results: dict) -> str:
    """A Markdown table of :func:`compare_arm`'s results."""
    def fmt(v):
        if isinstance(v, float):
            return f"{v:.3g}"
        if isinstance(v, list):
            return ", ".join(f"{x:.2f}" for x in v) or "-"
        return "-" if v is None else str(v)

    lines = ["| identifier | " + " | ".join(TABLE_KEYS) + " |",
             "|" + " --- |" * (len(TABLE_KEYS) + 1)]
    for ident, s in results.items():
        lines.append(f"| {ident} | " + " | ".join(fmt(s[k]) for k in TABLE_KEYS) + " |")
    return "\n".join(lines)
