"""``armlab bench balsi``: cost of a BaLSI update and real-time factor of the closed loop.

* ``update_ms``: one event's work inside the simulation (Z and G from the accumulators,
  the (4.20)/(4.22) QP, re-centring, the record), median over the events of the best
  of ``--repeat`` runs of both cases; ``update_ms_max`` the worst event there;
  ``update_isolated_ms``: Z, G and the QP alone on a recorded event (timeit).
* ``realtime_factor``: simulated / wall seconds of a ``--duration`` s run with BaLSI,
  best of ``--repeat``, the smaller of the two cases.

Targets: update <= 5 ms, 20 s simulation >= 20x real time.
"""

from __future__ import annotations

import numpy as np

from armlab.benchmarks import Option

NAME = "balsi"
HELP = "BaLSI update time (Z, G, QP) and real-time factor of 20 s closed-loop simulations"


OPTIONS = (
    Option("--repeat", 3, "positive_int", "runs per case, best kept (default 3)"),
    Option("--duration", None, "positive_float",
           "simulated seconds per run (default 20; the 7-DOF arm: its path's length)"),
    Option("--arm", "two-link", "choice", "the seed's two-link arm or the 7-DOF Baxter "
           "(update of Z, G and the QP; real-time factor)", choices=("two-link", "baxter")),
)


def run(repeat: int = 3, duration: float | None = None, arm: str = "two-link") -> dict:
    if arm == "baxter":
        from armlab.benchmarks.balsi_arm import bench_arm

        return bench_arm(repeat, duration)
    duration = 20.0 if duration is None else duration
    from armlab.benchmarks import time_call
    from armlab.controllers.balsi import gram_from_accumulators
    from armlab.controllers.balsi_update import LeastIncrementUpdater
    from armlab.diagrams.balsi_cases import make_case
    from armlab.experiments.balsi_run import run_case

    result = {}
    updates = []
    factors = []
    last_event = None
    for name in ("regulation", "tracking"):
        case = make_case(name, duration=duration)
        best = None
        per_event = None
        for _ in range(repeat):
            r = run_case(case, "balsi")
            ms = np.array([ev.update_ms for ev in r.events])
            per_event = ms if per_event is None else np.minimum(per_event, ms)
            if best is None or r.summary["wall_s"] < best.summary["wall_s"]:
                best = r
        factor = best.summary["t_end_s"] / best.summary["wall_s"]
        factors.append(factor)
        updates.extend(per_event.tolist())
        result[f"realtime_factor_{name}"] = factor
        result[f"wall_s_{name}"] = best.summary["wall_s"]
        result[f"events_{name}"] = len(best.events)
        last_event = best.events[0], case
    ev, case = last_event
    updater = LeastIncrementUpdater(case.lower, case.upper, case.gamma, case.law, case.rank_rtol)
    relaxed = LeastIncrementUpdater(case.lower, case.upper, case.gamma, "relaxed")
    G = np.array(ev.G).reshape(4, 4)
    Z = np.array(ev.Z)
    theta = np.array(ev.theta_before)
    acc = np.zeros(40)
    result.update({
        "update_ms": float(np.median(updates)),
        "update_ms_max": float(np.max(updates)),
        "update_isolated_ms": 1e3 * time_call(lambda: (gram_from_accumulators(acc, 1.0),
                                                       updater.update(G, Z, theta))),
        "update_relaxed_4_22_ms": 1e3 * time_call(lambda: relaxed.update(G, Z, theta)),
        "realtime_factor": float(min(factors)),
        "duration_s": duration,
        "repeat": repeat,
        "target_update_ms": 5.0,
        "target_realtime_factor": 20.0,
    })
    return result
