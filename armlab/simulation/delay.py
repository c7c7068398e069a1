"""Running the delayed loop of :mod:`armlab.diagrams.delay`.

* :func:`delay_watches`: the divergence bounds (the shared mechanism of
  :mod:`armlab.simulation.simulate`);
* :func:`simulate_delay`: one run, its logs re-timed (:class:`DelayRun`), which
  :func:`armlab.scoring.delay.metrics` scores.

Drake publishes a periodic log at t_k before the discrete updates of t_k, so a held
signal (a torque) logged at t_k is the value held over [t_{k-1}, t_k); :func:`collect`
re-times those to the start of their hold interval. The prediction is computed, not
held: its sample at t_k is P(t_k).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armlab.diagrams.built import BuiltDiagram
from armlab.simulation.simulate import Watch, run_simulation, watch_port

#: Error-controlled integration of the continuous plant (see README: chosen by the
#: accuracy/speed study in ``armlab delay study``).
DEFAULT_INTEGRATOR = "runge_kutta5"
DEFAULT_ACCURACY = 1e-6
#: With friction (or the plant's own joint damping unknown to the remote side) the
#: wrist's I / b (0.6 ms at 0.5 N m s/rad) and the smoothed Coulomb slope make the plant
#: stiff: an explicit scheme needs ~1e5 steps for 6 s, Drake's velocity-implicit Euler
#: (error-controlled, step doubling) steps through it.
STIFF_INTEGRATOR = "velocity_implicit_euler"
STIFF_ACCURACY = 1e-4
#: Drake schemes without an error estimate (fixed step = ``max_step``).
FIXED_STEP_INTEGRATORS = ("runge_kutta2", "explicit_euler", "semi_explicit_euler")
#: Divergence bounds (the watches of :func:`delay_watches`).
ERROR_BOUND_RAD = 1.0
JOINT_RANGE_MARGIN_RAD = 0.5
VELOCITY_BOUND_RAD_S = 20.0
#: The watch on the controller's output (a blow-up there is the controller's).
COMMAND_WATCH = "commanded torque"


def plant_limits(built) -> tuple:
    """(lower, upper, effort): the plant's joint ranges (rad) and actuator effort limits
    (N m), read from its MultibodyPlant, or the loop's own ``limits`` where it has no
    plant (:mod:`armlab.simulation.delay_kernel`: the same URDF's)."""
    limits = getattr(built, "limits", None)
    if limits is not None:
        return limits
    plant = built.plant
    effort = np.array([plant.get_joint_actuator(i).effort_limit()
                       for i in plant.GetJointActuatorIndices()])
    return plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits(), effort


def plant_checks(built, error_bound: float | None = None):
    """(name, f(t, x) -> array, bound) of the plant's own bounds (default error bound
    :data:`ERROR_BOUND_RAD`)."""
    error_bound = ERROR_BOUND_RAD if error_bound is None else error_bound
    path = built.handles.path
    lower, upper, _ = plant_limits(built)
    n = built.handles.q0.size

    def outside(t, x):
        q = x[:n]
        return np.maximum(np.maximum(lower - q, q - upper), 0.0)

    return [("joint excursion beyond its range (rad)", outside, JOINT_RANGE_MARGIN_RAD),
            ("joint speed (rad/s)", lambda t, x: x[n:], VELOCITY_BOUND_RAD_S),
            ("tracking error (rad)", lambda t, x: path.q(t) - x[:n], error_bound)]


def delay_watches(built: BuiltDiagram, error_bound: float = ERROR_BOUND_RAD):
    """Stop a run once divergence is certain.

    * the plant state or the commanded torque is not finite;
    * a joint is more than :data:`JOINT_RANGE_MARGIN_RAD` outside its range (the real
      arm would be on its hard stops: the model has none);
    * a joint speed exceeds :data:`VELOCITY_BOUND_RAD_S` (5x Baxter's fastest joint);
    * |q_des - q| exceeds ``error_bound`` on any joint (default 1 rad: no run that
      recovers comes near it; the largest error of a stable run in the study is the
      one the arm builds up while it waits for the first torque, about 0.25 rad at
      D = 1 s).
    """
    plant = built.plant
    port = plant.get_state_output_port()
    cache = {"t": None}

    def state(root):
        # the monitor asks every watch at the end of each step: read the state once
        t = root.get_time()
        if cache["t"] != t:
            cache["x"] = port.Eval(plant.GetMyContextFromRoot(root))
            cache["t"] = t
        return cache["x"]

    watches = [Watch("plant state", state)]
    controller = built.systems.get("controller")
    if controller is not None:  # the impedance baseline sends no torque
        watches.append(watch_port(COMMAND_WATCH, controller,
                                  controller.GetOutputPort("commanded_torque")))
    for name, f, bound in plant_checks(built, error_bound):
        watches.append(Watch(name, lambda root, f=f: f(root.get_time(), state(root)), bound))
    return watches


@dataclass
class DelayRun:
    """Logs of one run, re-timed; ``outcome`` from run_simulation."""

    outcome: object
    t: np.ndarray            # state sample times t_k
    x: np.ndarray            # (K, 2n) plant state at t_k
    q_des: np.ndarray        # (K, n) desired path at t_k
    t_hold: np.ndarray       # start of each hold interval of the torques below
    commanded: np.ndarray    # tau_j computed at t_hold[j]
    applied: np.ndarray      # torque applied on [t_hold[j], t_hold[j] + Ts)
    prediction: np.ndarray   # state the law acted on at t_hold[j] (P or X; (K, 0)
    #                          without a torque controller)
    wall_s: float
    integrator: str = ""
    steps: int = 0
    disturbance: np.ndarray | None = None  # remote disturbance estimate at t_hold[j]
    events: tuple = ()                      # the identifier's BaLSI events (adaptive)
    theta_final: np.ndarray | None = None   # its estimate at the end


def collect(built: BuiltDiagram, simulator) -> tuple:
    """(t, x, t_hold, commanded, applied, prediction) from the loggers (module doc)."""
    ctx = simulator.get_context()
    logs = {k: built.log(k, ctx) for k in built.loggers}
    t = logs["state"].sample_times()
    x = logs["state"].data().T
    period = built.config["period_s"]
    # held signals: the sample logged at t_k is the value held on [t_{k-1}, t_k)
    tl = logs["commanded_torque"].sample_times()
    keep = tl > 0.5 * period
    t_hold = tl[keep] - period
    if "prediction" in logs:
        pred = logs["prediction"].data().T[:t_hold.size]
    else:
        pred = np.zeros((t_hold.size, 0))
    return (t, x, t_hold, logs["commanded_torque"].data().T[keep],
            logs["applied_torque"].data().T[keep], pred)


def default_integrator(built: BuiltDiagram) -> tuple[str, float]:
    """(integrator, accuracy) for this diagram's continuous plant: RK5 at 1e-6, or
    :data:`STIFF_INTEGRATOR` when friction or unmodelled joint damping make it stiff."""
    plant = built.config.get("plant", {})
    fr = plant.get("friction", (0.0, 0.0))
    if fr[0] > 0 or fr[1] > 0 or plant.get("damping"):
        return STIFF_INTEGRATOR, STIFF_ACCURACY
    return DEFAULT_INTEGRATOR, DEFAULT_ACCURACY


def simulate_delay(built: BuiltDiagram, duration: float, *,
                   integrator: str | None = None, accuracy: float | None = None,
                   max_step: float | None = None, watches=None, context=None) -> DelayRun:
    """Run ``built`` for ``duration`` s through the shared divergence mechanism.

    A continuous plant is integrated by ``integrator`` (a Drake scheme name; default
    :func:`default_integrator`) with at most ``max_step`` (default Ts) per step and,
    when the scheme estimates its error, the target ``accuracy``; a discrete plant
    steps at its own time step.
    """
    from pydrake.systems.analysis import ResetIntegratorFromFlags, Simulator

    integ, acc = default_integrator(built)
    integrator, accuracy = integrator or integ, accuracy or acc
    context = context or built.initial_context()
    simulator = Simulator(built.diagram, context)
    if built.config["plant_time_step_s"] == 0.0:
        ResetIntegratorFromFlags(simulator, integrator, max_step or built.config["period_s"])
        if integrator not in FIXED_STEP_INTEGRATORS:
            simulator.get_mutable_integrator().set_target_accuracy(accuracy)
    watches = delay_watches(built) if watches is None else watches
    outcome, simulator = run_simulation(built.diagram, duration, watches, simulator=simulator)
    t, x, t_hold, cmd, app, pred = collect(built, simulator)
    n = built.handles.q0.size
    q_des = built.handles.path.sample_many(t)[0] if t.size else np.zeros((0, n))
    run = DelayRun(outcome, t, x, q_des, t_hold, cmd, app, pred, outcome.wall_s,
                   integrator=integrator if built.config["plant_time_step_s"] == 0.0
                   else "discrete plant",
                   steps=int(simulator.get_integrator().get_num_steps_taken()))
    ident = built.systems.get("identifier")
    if ident is not None:
        ictx = ident.GetMyContextFromRoot(simulator.get_context())
        run.events, run.theta_final = ident.events(ictx), ident.theta_hat(ictx)
    if "disturbance_estimate" in built.loggers:
        run.disturbance = built.log("disturbance_estimate",
                                    simulator.get_context()).data().T[:t_hold.size]
    return run
