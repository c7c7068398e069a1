"""``armlab bench predictor``: cost of one predictor step and of the delayed closed loop.

``step_ms``: wall time of one control step's prediction at D = 1.0 s, Ts = 0.01 s
(N = 100 periods), 7 DOF, for each scheme, best of ``--repeat`` timings over a run's
worth of states and inputs, with the default (compiled) backend; ``step_ms_python``
the same with the NumPy/Pinocchio reference backend. ``realtime_factor``: simulated
over wall seconds of the 6 s delayed closed loop (plant, spring, controller,
predictor, loggers, watches) with each predictor's default scheme, best of
``--repeat``; ``robust`` is the robust design (local loop, the robot's
observer, the observer-corrected roll-out with 4 sub-steps), ``robust_realistic`` the
same on the box's plant (friction 0.5 N m s/rad + 0.3 N m, saturation, noise 1e-3
rad: a stiff plant, velocity-implicit Euler), ``impedance`` the baseline,
``robust_adaptive`` the robust design with BaLSI inside (+20 % links, 1 kg payload;
identifier, physical projections at its events), ``robust_network`` the realistic
plant over a packet network (0.3 s + uniform 0.2 s jitter, 5 % loss with bursts, an
unknown clock offset, playout buffers, a 1 kHz robot clock). ``compiled_first_use_s``: building the first compiled predictor in this
process (Numba's start-up and loading the cached kernel; the first run after an
install also compiles it).
"""

from __future__ import annotations

import time

import numpy as np

from armlab.benchmarks import Option

NAME = "predictor"
HELP = "ms per predictor step (D = 1 s, Ts = 0.01 s, 7 DOF) and closed-loop real-time factor"

#: (label, predictor, method, substeps) timed by ``step_ms``.
SCHEMES = (
    ("rollout_heun2", "rollout", "heun2", 1, 0),
    ("rollout_heun", "rollout", "heun", 1, 0),
    ("rollout_rk4", "rollout", "rk4", 1, 0),
    ("integral_rk4", "integral", "rk4", 1, 0),
    ("integral_rk4_resync_every_N", "integral", "rk4", 1, 100),  # averaged over a window
)


OPTIONS = (
    Option("--repeat", 3, "positive_int", "timings to take the best of (default 3)"),
    Option("--steps", 200, "positive_int", "predictor steps per timing (default 200)"),
    Option("--no-closed-loop", False, "flag", "skip the 6 s closed-loop timing"),
    Option("--no-reference", False, "flag", "skip timing the Python reference backend"),
)


def time_steps(predictor, x0, u0, steps: int, repeat: int, seed: int = 0) -> float:
    """Best-of-``repeat`` seconds per ``predictor.step`` over varied states/inputs."""
    rng = np.random.default_rng(seed)
    n = x0.size // 2
    xs = x0 + np.concatenate([rng.normal(0, 0.01, (steps, n)), rng.normal(0, 0.05, (steps, n))],
                             axis=1)
    us = u0 + rng.normal(0, 0.5, (steps, n))
    best = np.inf
    for _ in range(repeat):
        s = predictor.initial_state(x0, u0)
        start = time.perf_counter()
        for k in range(steps):
            predictor.step(s, xs[k], us[k])
        best = min(best, (time.perf_counter() - start) / steps)
    return best


def _network_case(delay: float):
    """The robust design over a realistic network (jitter, loss with bursts, an unknown
    clock offset, a 1 kHz robot clock) with friction, saturation and a quantized
    encoder."""
    from dataclasses import replace

    from armlab.diagrams.delay_config import DelayConfig
    from armlab.diagrams.delay_parts import Network
    from armlab.models.network import Link

    link = Link(0.3, "uniform", 0.2, loss=0.05, burst_enter=0.01, burst_leave=0.5)
    base = DelayConfig.of(delay, design="robust", friction=(0.5, 0.3), saturate=True,
                          quantize=3.8e-4, noise=1e-4, output_delay=0.5)
    return base.replace(timing=replace(base.timing, network=Network(
        link, link, clock_offset=2.5, plan=20)))


def run(repeat: int = 3, steps: int = 200, no_closed_loop: bool = False,
        no_reference: bool = False) -> dict:
    from armlab.controllers.predictor import make_predictor
    from armlab.paths.pick_place import PickPlacePath
    from armlab.models.dynamics import ArmDynamics

    delay, period = 1.0, 0.01
    steps_n = int(round(delay / period))
    dyn = ArmDynamics("right")
    path = PickPlacePath()
    q0 = path.start
    x0 = np.concatenate([q0, np.zeros(7)])
    u0 = dyn.gravity(q0)
    start = time.perf_counter()
    make_predictor("rollout", dyn, period, steps_n)
    first_use = time.perf_counter() - start
    timings = {"compiled": {}, "python": {}}
    for backend in ("compiled",) + (() if no_reference else ("python",)):
        for label, name, method, substeps, resync in SCHEMES:
            pred = make_predictor(name, dyn, period, steps_n, method=method, substeps=substeps,
                                  resync=resync, backend=backend)
            timings[backend][label] = 1e3 * time_steps(pred, x0, u0, steps, repeat)
    from armlab.controllers.local_loop import inertia_scaled_damping, local_loop_model
    from armlab.controllers.observer_predictor import ObserverPredictor

    local = local_loop_model(dyn, inertia_scaled_damping(dyn, q0, 20.0))
    obs = ObserverPredictor(local, period, steps_n, observer_rate=15.0, disturbance_rate=0.3,
                            substeps=4)
    timings["compiled"]["observer_rollout_heun2x4"] = 1e3 * time_steps(obs, x0, 0 * u0, steps,
                                                                        repeat)
    # a model evaluation, for scale
    from armlab.benchmarks import time_call
    from armlab.models.kernels.arm_model import KernelModel
    from armlab.models.kernels.reference import ArmModel

    model, kernel = ArmModel(dyn), KernelModel(dyn)
    v0 = np.full(7, 0.1)
    per_eval = {}
    for label, method in (("rollout_heun2", "heun2"), ("rollout_rk4", "rk4")):
        evals = make_predictor("rollout", dyn, period, steps_n, method=method)
        evals.step(evals.initial_state(x0, u0), x0, u0)
        per_eval[label] = 1e3 * timings["compiled"][label] / evals.evaluations
    result = {"delay_s": delay, "period_s": period, "predictor_periods": steps_n,
              "step_ms": timings["compiled"],
              "step_target_ms": 1.0,
              # one f(X, U) from Python (reference), and compiled: one call from
              # Python, and per evaluation inside a compiled step
              "model_evaluation_us": 1e6 * time_call(lambda: model.accel(q0, v0, u0)),
              "model_evaluation_compiled_us": {
                  "call": 1e6 * time_call(lambda: kernel.accel(q0, v0, u0)),
                  "inside_step": per_eval},
              "compiled_first_use_s": first_use}
    if timings["python"]:
        result["step_ms_python"] = timings["python"]
    if not no_closed_loop:
        rtf, wall = _closed_loop_speed(delay, path, repeat)
        result["realtime_factor"] = rtf
        result["closed_loop_wall_s"] = wall
        result["realtime_target"] = 5.0
    return result


def _closed_loop_speed(delay: float, path, repeat: int) -> tuple[dict, dict]:
    """(real-time factor, best wall time in s) of each design's closed loop over the
    path, best of ``repeat``."""
    from armlab.diagrams.delay import make_delay_diagram
    from armlab.diagrams.delay_config import DelayConfig
    from armlab.simulation.delay import simulate_delay

    rtf, wall = {}, {}
    cases = {"rollout": DelayConfig.of(delay, "rollout"),
             "integral": DelayConfig.of(delay, "integral"),
             "delay_free": DelayConfig.of(0.0, "none"),
             "robust": DelayConfig.of(delay, design="robust"),
             "robust_realistic": DelayConfig.of(delay, design="robust", friction=(0.5, 0.3),
                                                saturate=True, noise=1e-3),
             "impedance": DelayConfig.of(delay, design="impedance"),
             "robust_adaptive": DelayConfig.of(delay, design="robust", adaptive="balsi",
                                               model_error=0.2, payload_kg=1.0),
             "robust_network": _network_case(delay)}
    for key, case in cases.items():
        best = np.inf
        for _ in range(repeat):
            r = simulate_delay(make_delay_diagram(case, path), path.duration)
            best = min(best, r.wall_s)
        wall[key] = best
        rtf[key] = path.duration / best
    return rtf, wall
