"""BaLSI on the 7-DOF arm over a region of unknowns, at seeded random points.

The region: every link's mass (and inertia) in the initial model off by a common
factor ``1 + e``, ``e`` uniform in :data:`MODEL_ERROR`; an unknown payload of uniform
mass in :data:`PAYLOAD_KG` with each centre-of-mass coordinate uniform in
``[-COM_M, COM_M]`` (gripper frame). Points come from ``numpy.random.default_rng(seed)``
in a fixed order, so a seed names a table; each point runs on every path of
``cases`` (``armlab.diagrams.balsi_arm_cases.CASES``). :data:`NAMED_POINTS` are added
in front: points where the ungated first estimates missed or diverged.

Per run: the status, the torque prediction relative to the identified part of the
torque (:mod:`armlab.scoring.torque_prediction`) after the first estimate the
identifier's gate let through (the first event that moved the estimate) and after
each event, and the event at which it first fell to <= 1 %; the first event the
identifier declared complete (its own bound on the prediction along the path <= 1 %,
armlab.controllers.balsi_chain) and the truth-based prediction there: the target is
<= 1 % after that event.
"""

from __future__ import annotations

import numpy as np

from armlab.experiments.balsi_arm import run_arm_case
from armlab.diagrams.balsi_arm_cases import CASES, make_arm_case
from armlab.errors import ArmlabInputError
from armlab.validation import positive_int

MODEL_ERROR = (-0.35, 0.35)
PAYLOAD_KG = (0.0, 2.0)
COM_M = 0.1
#: (case, model error, payload kg): the points the first estimates failed at
NAMED_POINTS = (("pick-place", -0.22, 1.3), ("energy-optimal", -0.22, 1.3),
                ("energy-optimal", 0.17, 0.45), ("energy-optimal", -0.35, 0.5),
                ("energy-optimal", -0.40, 0.5))
TARGET_REL = 0.01


def region_points(points: int, seed: int, cases=CASES, named: bool = True) -> list[dict]:
    """The runs of a region table: the named points, then ``points`` random ones on
    each path of ``cases``."""
    positive_int("points", points)
    for c in cases:
        if c not in CASES:
            raise ArmlabInputError(f"unknown case {c!r}; choose from {', '.join(CASES)}")
    rng = np.random.default_rng(seed)
    out = [dict(case=c, model_error=e, payload_kg=m, payload_com=(0.0, 0.0, 0.0),
                source="named") for c, e, m in (NAMED_POINTS if named else ())]
    for k in range(points):
        e = float(rng.uniform(*MODEL_ERROR))
        m = float(rng.uniform(*PAYLOAD_KG))
        com = tuple(float(x) for x in rng.uniform(-COM_M, COM_M, 3))
        out += [dict(case=c, model_error=e, payload_kg=m, payload_com=com,
                     source=f"seed {seed} #{k}") for c in cases]
    return out


def run_point(point: dict) -> dict:
    """One BaLSI run of a region point; the row of the table."""
    case = make_arm_case(point["case"], payload_kg=point["payload_kg"],
                         payload_com=point["payload_com"], model_error=point["model_error"])
    s = run_arm_case(case, "balsi").summary
    rel = s["torque_prediction_rel_after_event"]
    used = [k for k, d in enumerate(s["determined_parameters"]) if d is None or d > 0]
    first = used[0] if used else None
    met = [k for k, r in enumerate(rel) if r is not None and r <= TARGET_REL]
    return {**point, "payload_com": list(point["payload_com"]),
            "status": s["status"], "t_end_s": s["t_end_s"],
            "divergence_reason": s["divergence_reason"],
            "events": len(rel),
            "first_estimate_event": None if first is None else first + 1,
            "first_estimate_time_s": None if first is None else s["trigger_times_s"][first],
            "first_estimate_rel": None if first is None else rel[first],
            "rel_after_event": rel,
            "first_event_within_target": None if not met else met[0] + 1,
            "time_within_target_s": None if not met else s["trigger_times_s"][met[0]],
            "first_complete_event": s["first_complete_event"],
            "first_complete_time_s": s["first_complete_event_s"],
            "rel_after_first_complete": s["torque_prediction_rel_after_first_complete"],
            "predicted_bound_rel": s["predicted_bound_rel"],
            "rel_initial": s["torque_prediction_rel_initial"],
            "rel_final": s["torque_prediction_rel"],
            "tracking_error_last_2s_rad": s["tracking_error_last_2s_rad"],
            "max_abs_angle_error_rad": s["max_abs_angle_error_rad"]}


def run_region(points: int = 30, seed: int = 0, cases=CASES, named: bool = True,
               progress=None) -> dict:
    """Every run of :func:`region_points`; the rows and the counts against the targets
    (no divergence; <= 1 % after the first gated estimate; <= 1 % after the first
    complete event)."""
    rows = []
    for p in region_points(points, seed, cases, named):
        rows.append(run_point(p))
        if progress is not None:
            progress(rows[-1])
    ok = [r for r in rows if r["status"] == "ok"]
    first_met = [r for r in rows if r["first_estimate_rel"] is not None
                 and r["first_estimate_rel"] <= TARGET_REL]
    return {"seed": seed, "points": points, "runs": len(rows), "rows": rows,
            "region": {"model_error": list(MODEL_ERROR), "payload_kg": list(PAYLOAD_KG),
                       "com_m": COM_M},
            "ok": len(ok), "diverged": len(rows) - len(ok),
            "first_estimate_within_target": len(first_met),
            "worst_final_rel": max((r["rel_final"] for r in ok), default=None),
            "latest_time_within_target_s": max(
                (r["time_within_target_s"] for r in ok
                 if r["time_within_target_s"] is not None), default=None),
            "never_within_target": sum(r["time_within_target_s"] is None for r in rows),
            **_complete_counts(rows)}


def _complete_counts(rows) -> dict:
    done = [r for r in rows if r["first_complete_event"] is not None]
    times = [r["first_complete_time_s"] for r in done]
    truth = [r["rel_after_first_complete"] for r in done]
    return {"complete": len(done), "never_complete": len(rows) - len(done),
            "complete_within_target": sum(x is not None and x <= TARGET_REL for x in truth),
            "first_complete_s_range": [min(times), max(times)] if times else None,
            "worst_rel_after_first_complete": max((x for x in truth if x is not None),
                                                  default=None)}


def region_table(result: dict) -> str:
    """A Markdown table of :func:`run_region` (percent of the identified torque)."""
    def pct(x):
        return "-" if x is None else f"{100 * x:.3g}"

    lines = ["| path | links | payload (kg) | com (m) | status | first estimate: event, t (s), % "
             "| <= 1 % from: event, t (s) | complete: event, t (s), % | final % "
             "| last-2 s error (rad) |",
             "|" + " --- |" * 10]
    for r in result["rows"]:
        com = ", ".join(f"{c:.3f}" for c in r["payload_com"])
        first = "-" if r["first_estimate_event"] is None else \
            f"{r['first_estimate_event']}, {r['first_estimate_time_s']:.2f}, " \
            f"{pct(r['first_estimate_rel'])}"
        met = "never" if r["first_event_within_target"] is None else \
            f"{r['first_event_within_target']}, {r['time_within_target_s']:.2f}"
        done = "never" if r["first_complete_event"] is None else \
            f"{r['first_complete_event']}, {r['first_complete_time_s']:.2f}, " \
            f"{pct(r['rel_after_first_complete'])}"
        track = r["tracking_error_last_2s_rad"]
        lines.append(f"| {r['case']} | {100 * r['model_error']:+.1f} % | {r['payload_kg']:.2f} "
                     f"| ({com}) | {r['status']} | {first} | {met} | {done} | {pct(r['rel_final'])} | "
                     f"{'-' if track is None else f'{track:.3g}'} |")
    lines.append(f"\n{result['runs']} runs (seed {result['seed']}): {result['ok']} ok, "
                 f"{result['diverged']} diverged; <= 1 % after the first gated estimate: "
                 f"{result['first_estimate_within_target']}; never <= 1 %: "
                 f"{result['never_within_target']}; <= 1 % by "
                 f"{result['latest_time_within_target_s']} s at the latest; declared complete: "
                 f"{result['complete']} (times {result['first_complete_s_range']} s), <= 1 % "
                 f"after it: {result['complete_within_target']}, worst "
                 f"{pct(result['worst_rel_after_first_complete'])} %")
    return "\n".join(lines)


__all__ = ["NAMED_POINTS", "region_points", "region_table", "run_point", "run_region"]
