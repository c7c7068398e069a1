"""Running and scoring the diagrams of :mod:`armlab.diagrams.robust_delay`.

The same divergence watches as the seed diagram (:func:`armlab.diagrams.delay.delay_watches`:
non-finite state or torque, a joint 0.5 rad past its range, 20 rad/s, |e| > 1 rad), the
same logs re-timed to their hold intervals (:class:`armlab.diagrams.delay.DelayRun`),
and the same figures of merit (:func:`armlab.diagrams.delay_study.metrics`: max |e|
over [D + 3 s, end]).

Integration. Without friction the continuous plant is integrated as in the seed
diagram (RK5, accuracy 1e-6, steps <= Ts). With friction the wrist's I / b (0.6 ms at
0.5 N m s/rad) and the smoothed Coulomb slope make the plant stiff: an explicit scheme
needs ~1e5 steps for 6 s, so :func:`default_integrator` switches to Drake's
velocity-implicit Euler (error-controlled, step doubling), which steps through it.
"""

from __future__ import annotations

import time

import numpy as np

from armlab.diagrams.delay import (
    DEFAULT_ACCURACY,
    DEFAULT_INTEGRATOR,
    ERROR_BOUND_RAD,
    FIXED_STEP_INTEGRATORS,
    JOINT_RANGE_MARGIN_RAD,
    VELOCITY_BOUND_RAD_S,
    DelayRun,
)

#: Integrator and accuracy for a stiff (friction) plant (module docstring).
STIFF_INTEGRATOR = "velocity_implicit_euler"
STIFF_ACCURACY = 1e-4


def default_integrator(built) -> tuple[str, float]:
    """(integrator, accuracy) for this diagram's plant."""
    fr = built.config["plant"]["friction"]
    if fr[0] > 0 or fr[1] > 0 or built.config["plant"]["damping"]:
        return STIFF_INTEGRATOR, STIFF_ACCURACY
    return DEFAULT_INTEGRATOR, DEFAULT_ACCURACY


def robust_watches(built, error_bound: float = ERROR_BOUND_RAD):
    """The seed diagram's divergence watches, on a BuiltDiagram."""
    from armlab.diagrams.simulate import Watch, watch_port

    plant, path = built.plant, built.handles["path"]
    lower, upper = plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits()
    n = built.handles["q0"].size
    port = plant.get_state_output_port()
    cache = {"t": None}

    def state(root):
        t = root.get_time()
        if cache["t"] != t:
            cache["x"] = port.Eval(plant.GetMyContextFromRoot(root))
            cache["t"] = t
        return cache["x"]

    def outside(root):
        q = state(root)[:n]
        return np.maximum(np.maximum(lower - q, q - upper), 0.0)

    watches = [Watch("plant state", state)]
    ctrl = built.systems.get("controller")
    if ctrl is not None:
        watches.append(watch_port("commanded torque", ctrl,
                                  ctrl.GetOutputPort("commanded_torque")))
    watches += [
        Watch("joint excursion beyond its range (rad)", outside, JOINT_RANGE_MARGIN_RAD),
        Watch("joint speed (rad/s)", lambda r: state(r)[n:], VELOCITY_BOUND_RAD_S),
        Watch("tracking error (rad)", lambda r: path.q(r.get_time()) - state(r)[:n],
              error_bound),
    ]
    return watches


def collect_built(built, simulator):
    """(t, x, t_hold, commanded, applied, prediction) from a BuiltDiagram's loggers."""
    ctx = simulator.get_context()
    logs = {k: v.FindLog(ctx) for k, v in built.loggers.items()}
    t = logs["state"].sample_times()
    x = logs["state"].data().T
    T = built.config["period_s"]
    tl = logs["commanded_torque"].sample_times()
    keep = tl > 0.5 * T
    t_hold = tl[keep] - T

    def held(name, width):
        if name not in logs:
            return np.zeros((int(keep.sum()), 0))
        return logs[name].data().T[keep]

    return t, x, t_hold, held("commanded_torque", 7), held("applied_torque", 7), \
        held("prediction", 14)


def simulate_built(built, duration: float, *, integrator: str | None = None,
                   accuracy: float | None = None, watches=None) -> DelayRun:
    """Run ``built`` for ``duration`` s through :func:`run_simulation` (watches)."""
    from pydrake.systems.analysis import ResetIntegratorFromFlags, Simulator

    from armlab.diagrams.simulate import run_simulation

    integ, acc = default_integrator(built)
    integrator, accuracy = integrator or integ, accuracy or acc
    simulator = Simulator(built.diagram, built.initial_context())
    ResetIntegratorFromFlags(simulator, integrator, built.config["period_s"])
    if integrator not in FIXED_STEP_INTEGRATORS:
        simulator.get_mutable_integrator().set_target_accuracy(accuracy)
    watches = robust_watches(built) if watches is None else watches
    outcome, simulator = run_simulation(built.diagram, duration, watches, simulator=simulator)
    t, x, t_hold, cmd, app, pred = collect_built(built, simulator)
    path = built.handles["path"]
    q_des = path.sample_many(t)[0] if t.size else np.zeros((0, 7))
    run = DelayRun(outcome, t, x, q_des, t_hold, cmd, app, pred, outcome.wall_s)
    run.integrator = integrator
    run.steps = simulator.get_integrator().get_num_steps_taken()
    if "disturbance_estimate" in built.loggers:
        log = built.loggers["disturbance_estimate"].FindLog(simulator.get_context())
        run.disturbance = log.data().T
    return run


def run_robust_case(config, duration: float = 6.0, **kwargs):
    """Build, run and score one configuration; (result dict, run, built)."""
    from armlab.diagrams.delay_study import metrics
    from armlab.diagrams.robust_delay import make_robust_delay_diagram

    start = time.perf_counter()
    built = make_robust_delay_diagram(config, **{k: kwargs.pop(k) for k in
                                                 ("path", "options") if k in kwargs})
    run = simulate_built(built, duration, **kwargs)
    result = dict(built.config)
    result.update(metrics(run, built.config["delay_s"],
                          effort_limits=built.handles["robot_model"].effort_limits))
    result["build_and_run_wall_s"] = time.perf_counter() - start
    result["plant_integrator"] = run.integrator
    result["plant_steps"] = int(run.steps)
    return result, run, built


def realtime_factor(config, repeat: int = 3, duration: float = 6.0) -> dict:
    """Simulated over wall seconds of the 6 s closed loop (best of ``repeat``), as
    ``armlab bench predictor`` measures the seed's: build once per repeat, time the run
    (plant, local loop, observers, controller, loggers, watches)."""
    from armlab.diagrams.robust_delay import make_robust_delay_diagram

    best, steps = float("inf"), None
    for _ in range(repeat):
        built = make_robust_delay_diagram(config)
        run = simulate_built(built, duration)
        if run.outcome.status == "ok" and run.wall_s < best:
            best, steps = run.wall_s, run.steps
    return {"wall_s": best, "realtime_factor": duration / best, "plant_steps": steps}
