"""``armlab bench energy``: cost of E(B) (2.20), its gradient, and the alternatives profiled."""

from __future__ import annotations

import time

import numpy as np

from armlab.benchmarks import Option

NAME = "energy"
HELP = "ms per energy evaluation / gradient at N = 800, against a plain MultibodyPlant loop"


OPTIONS = (
    Option("--quick", False, "flag", "fewer repetitions (for tests); figures are noisier"),
)


def run(quick: bool = False) -> dict:
    import pinocchio as pin

    from armlab.benchmarks import time_call
    from armlab.optimization.energy import EnergyCost, drake_energy
    from armlab.optimization.trajectory import B_MAX, B_MIN

    repeat = 3 if quick else 5
    min_time = 0.05 if quick else 0.3
    start = time.perf_counter()
    cost = EnergyCost()
    B = cost.trajectory.B.copy()
    cost.energy(B)  # compile / load the kernels before timing
    cost.gradient(B)
    batch = np.random.default_rng(0).uniform(B_MIN, B_MAX, (64, 7))
    out = {
        "N": cost.N,
        "energy_eval_ms": time_call(lambda: cost.energy(B), repeat, min_time=min_time),
        "gradient_ms": time_call(lambda: cost.gradient(B), repeat, min_time=min_time),
        "batch_eval_ms": time_call(lambda: cost.energy_batch(batch), repeat,
                                   min_time=min_time) / len(batch),
    }
    # the plain MultibodyPlant loop, measured in the same run (build excluded)
    drake_energy(B)
    out["drake_loop_ms"] = min(_time_once(lambda: drake_energy(B)) for _ in range(repeat))
    # alternatives profiled when choosing the fast path (torques only, no energy sum)
    dyn = cost.dynamics
    s = cost.trajectory.evaluate(cost.t, B)
    Q, V, A = (np.ascontiguousarray(s[k].T) for k in ("q", "qd", "qdd"))
    m, d = dyn.model, dyn.data

    def rnea_loop():
        for k in range(len(Q)):
            pin.rnea(m, d, Q[k], V[k], A[k])

    def derivatives_loop():
        for k in range(len(Q)):
            pin.computeRNEADerivatives(m, d, Q[k], V[k], A[k])

    pool = pin.ModelPool(m, 1)
    Qc, Vc, Ac = (np.asfortranarray(x.T) for x in (Q, V, A))
    tau = np.zeros((7, len(Q)), order="F")
    out["pinocchio_rnea_loop_ms"] = min(_time_once(rnea_loop) for _ in range(repeat))
    out["pinocchio_rnea_in_parallel_1thread_ms"] = time_call(
        lambda: pin.rneaInParallel(1, pool, Qc, Vc, Ac, tau), repeat, min_time=min_time)
    out["pinocchio_rnea_derivatives_loop_ms"] = min(_time_once(derivatives_loop)
                                                    for _ in range(repeat))
    out["kernel_rnea_ms"] = time_call(lambda: cost.rnea(Q, V, A), repeat, min_time=min_time)
    for k in list(out):
        if k.endswith("_ms") and k not in ("drake_loop_ms", "pinocchio_rnea_loop_ms",
                                           "pinocchio_rnea_derivatives_loop_ms"):
            out[k] *= 1e3  # time_call gives seconds
    out["speedup_vs_drake_loop"] = out["drake_loop_ms"] / out["energy_eval_ms"]
    out["targets"] = {"energy_eval_ms": 1.5, "gradient_ms": 5.0}
    out["meets_targets"] = bool(out["energy_eval_ms"] <= 1.5 and out["gradient_ms"] <= 5.0)
    out["wall_s"] = time.perf_counter() - start
    return out


def _time_once(fn) -> float:
    t = time.perf_counter()
    fn()
    return 1e3 * (time.perf_counter() - t)
