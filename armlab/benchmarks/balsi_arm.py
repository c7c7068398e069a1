"""Cost of the 7-DOF BaLSI update and real-time factor of its closed loop.

Not a registered benchmark on its own (no ``NAME``): :func:`bench_arm` is meant to
back ``armlab bench balsi --arm baxter``.

* ``update_ms``: one event's work inside the simulation (Z and G from the
  accumulators, eigendecomposition, (4.20) or (4.22), the record), median over the
  events of the best of ``repeat`` runs of both paths; ``update_ms_max`` the worst;
* ``update_isolated_ms``: Z, G and the update alone on the identifier's state at the
  end of a run (timeit best of 5);
* ``sample_us``: one identifier sample (regressor rows and the accumulator step);
* ``realtime_factor``: simulated / wall seconds of the closed loop with BaLSI, best of
  ``repeat``, the smaller of the two paths.

Targets: update <= 20 ms, closed loop >= 5x real time. NumPy's OpenBLAS
starts threads even for 43 x 43 problems; on a shared machine a descheduled thread
costs tens of ms at the tail, so measure with ``OPENBLAS_NUM_THREADS=1``.
"""

from __future__ import annotations

import numpy as np


def bench_arm(repeat: int = 3, duration: float | None = None, cases=("pick-place",
                                                                     "energy-optimal")) -> dict:
    """The figures above as a JSON-ready dict."""
    from armlab.benchmarks import time_call
    from armlab.diagrams.balsi_arm import make_arm_balsi_diagram
    from armlab.experiments.balsi_arm import make_simulator, run_arm_case
    from armlab.diagrams.balsi_arm_cases import make_arm_case
    from armlab.simulation.simulate import run_simulation

    result = {}
    updates, factors = [], []
    for name in cases:
        case = make_arm_case(name, duration=duration)
        best, per_event = None, None
        for _ in range(repeat):
            s = run_arm_case(case, "balsi").summary
            ms = np.array(s["update_ms"])
            per_event = ms if per_event is None or per_event.size != ms.size \
                else np.minimum(per_event, ms)
            if best is None or s["wall_s"] < best["wall_s"]:
                best = s
        updates.extend(per_event.tolist())
        factors.append(best["realtime_factor"])
        result[f"realtime_factor_{name}"] = best["realtime_factor"]
        result[f"wall_s_{name}"] = best["wall_s"]
        result[f"simulated_s_{name}"] = best["t_end_s"]
        result[f"events_{name}"] = len(best["trigger_times_s"])
    case = make_arm_case(cases[0], duration=duration)
    built = make_arm_balsi_diagram(case, "balsi")
    simulator = make_simulator(built, case)
    run_simulation(built.diagram, case.run_duration(built.handles.path), simulator=simulator)
    ident = built["identifier"]
    ictx = ident.GetMyContextFromRoot(simulator.get_context())
    x = ident.accumulator(ictx)
    theta = ident.internal(ident.theta_hat(ictx))
    q = built.handles.q0
    rows = ident.rows(np.concatenate([q, 0.1 * np.ones(7)]))
    tau = np.zeros(7)

    def update():
        G, Z, W = ident.acc.gram(x)
        return ident.updater.update(G, Z, theta, window=W)

    def sample():
        y = x.copy()
        r = ident.rows(np.concatenate([q, 0.1 * np.ones(7)]))
        ident.acc.step(y, ident.h, r, tau, rows)

    result.update({
        "update_ms": float(np.median(updates)),
        "update_ms_max": float(np.max(updates)),
        "update_isolated_ms": 1e3 * time_call(update),
        "sample_us": 1e6 * time_call(sample),
        "realtime_factor": float(min(factors)),
        "base_parameters": ident.p,
        "repeat": repeat,
        "target_update_ms": 20.0,
        "target_realtime_factor": 5.0,
    })
    return result
