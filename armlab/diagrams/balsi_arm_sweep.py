"""BaLSI on the 7-DOF arm over a grid of unknowns: link-mass errors up to +-30 %,
payloads of 0.5-2 kg with the centre of mass on or off the gripper axis.

``python -m armlab.diagrams.balsi_arm_sweep [pick-place|energy-optimal]`` prints one
row per scenario: BaLSI's status and events, the torque prediction after the second
and third events (percent of the identified part of the torque, held-out path
states) and the tracking error over the last 2 s against the exact model's.
"""

from __future__ import annotations

from armlab.diagrams.balsi_arm import run_arm_case
from armlab.diagrams.balsi_arm_cases import make_arm_case

SCENARIOS = (
    (0.3, 1.0, (0.0, 0.0, 0.0)),
    (-0.3, 1.0, (0.0, 0.0, 0.0)),
    (0.3, 0.0, (0.0, 0.0, 0.0)),
    (0.3, 0.5, (0.0, 0.0, 0.0)),
    (0.3, 2.0, (0.0, 0.0, 0.0)),
    (0.3, 1.0, (0.05, -0.03, 0.08)),
    (-0.3, 2.0, (-0.04, 0.06, 0.1)),
    (0.0, 1.0, (0.0, 0.0, 0.0)),
)


def sweep(name: str = "pick-place", scenarios=SCENARIOS) -> list[dict]:
    rows = []
    for err, kg, com in scenarios:
        case = make_arm_case(name, payload_kg=kg, payload_com=com, model_error=err)
        b = run_arm_case(case, "balsi").summary
        ex = run_arm_case(case, "exact").summary
        # relative to the part of the torque the identifier estimates
        # (armlab.diagrams.torque_prediction), not to the whole torque
        pct = [100 * x for x in b["torque_prediction_rel_after_event"]]
        rows.append({
            "model_error": err, "payload_kg": kg, "payload_com_m": list(com),
            "status": b["status"], "trigger_times_s": b["trigger_times_s"],
            "prediction_pct_after_event_2": pct[1] if len(pct) > 1 else None,
            "prediction_pct_after_event_3": pct[2] if len(pct) > 2 else None,
            "prediction_pct_final": 100 * b["torque_prediction_rel"],
            "tracking_last_2s_rad": b["tracking_error_last_2s_rad"],
            "tracking_ratio_to_exact": b["tracking_error_last_2s_rad"]
            / ex["tracking_error_last_2s_rad"],
            "max_abs_angle_error_rad": b["max_abs_angle_error_rad"],
            "realtime_factor": b["realtime_factor"],
        })
    return rows


def sweep_table(rows) -> str:
    def f(x):
        return "-" if x is None else f"{x:.3g}"

    lines = ["| link masses | payload (kg) | com (m) | status | events (s) | pred. % after 2nd | "
             "after 3rd | final | last-2 s error (rad) | / exact | max error (rad) |",
             "|" + " --- |" * 11]
    for r in rows:
        lines.append(
            f"| {100 * r['model_error']:+.0f} % | {r['payload_kg']:g} | "
            f"{tuple(r['payload_com_m'])} | {r['status']} | "
            f"{', '.join(f'{t:.2f}' for t in r['trigger_times_s'])} | "
            f"{f(r['prediction_pct_after_event_2'])} | {f(r['prediction_pct_after_event_3'])} | "
            f"{f(r['prediction_pct_final'])} | {f(r['tracking_last_2s_rad'])} | "
            f"{f(r['tracking_ratio_to_exact'])} | {f(r['max_abs_angle_error_rad'])} |")
    return "\n".join(lines)


if __name__ == "__main__":
    import sys

    print(sweep_table(sweep(sys.argv[1] if len(sys.argv) > 1 else "pick-place")))
