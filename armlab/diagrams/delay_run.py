"""Running the delayed loop of :mod:`armlab.diagrams.delay` and scoring a run.

* :func:`delay_watches`: the divergence bounds (the shared mechanism of
  :mod:`armlab.diagrams.simulate`);
* :func:`simulate_delay`: one run, its logs re-timed (:class:`DelayRun`);
* :func:`metrics`: its figures of merit (the JSON keys of ``armlab delay run``), scored
  by :mod:`armlab.scoring.tracking`.

Drake publishes a periodic log at t_k before the discrete updates of t_k, so a held
signal (a torque) logged at t_k is the value held over [t_{k-1}, t_k); :func:`collect`
re-times those to the start of their hold interval. The prediction is computed, not
held: its sample at t_k is P(t_k).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armlab.diagrams.built import BuiltDiagram
from armlab.paths.pick_place import motion_of
from armlab.diagrams.simulate import Watch, run_simulation, watch_port
from armlab.scoring.tracking import (
    DEFAULT_OK_BOUND_RAD,
    error_at_stop,
    score_tracking,
    stop_reason,
    tracking_status,
)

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
#: The tail error window: [D + SETTLE_S, end].
SETTLE_S = 3.0
#: The adaptive study's window: the last 2 s.
LAST_WINDOW_S = 2.0


def plant_limits(built) -> tuple:
    """(lower, upper, effort): the plant's joint ranges (rad) and actuator effort limits
    (N m), read from its MultibodyPlant, or the loop's own ``limits`` where it has no
    plant (:mod:`armlab.diagrams.delay_kernel`: the same URDF's)."""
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


def prediction_error(run: DelayRun, delay: float, period: float) -> dict | None:
    """max |P(t_k) - X(t_k + D)| over the run (q in rad, qd in rad/s)."""
    N = int(round(delay / period))
    n = run.q_des.shape[1]
    k = np.arange(run.prediction.shape[0])
    k = k[k + N < run.x.shape[0]]
    if not k.size:
        return None
    d = run.prediction[k] - run.x[k + N]
    return {"q_rad": float(np.abs(d[:, :n]).max()), "v_rad_s": float(np.abs(d[:, n:]).max())}


def plant_left_bounds_at(built: BuiltDiagram, run: DelayRun,
                         error_bound: float = ERROR_BOUND_RAD) -> float | None:
    """When the logged plant state first left one of its bounds (not the controller's
    torque), or None if it never did."""
    if not run.t.size:
        return None
    for k, (t, x) in enumerate(zip(run.t, run.x)):
        if not np.all(np.isfinite(x)):
            return float(t)
        for _, f, bound in plant_checks(built, error_bound):
            if float(np.abs(f(t, x)).max()) > bound:
                return float(t)
    return None


def window_error(run: DelayRun, start: float) -> float | None:
    """max |q_des - q| over [start, end] of a run's log, rad (None if it ends before
    ``start``): a reference run scored over another run's window."""
    n = run.q_des.shape[1]
    return score_tracking(run.t, run.q_des - run.x[:, :n], tail_start=start,
                          whole_start=start)["tail_max_abs_rad"]


def metrics(run: DelayRun, built: BuiltDiagram,
            ok_bound: float = DEFAULT_OK_BOUND_RAD) -> dict:
    """Figures of merit of one run, scored by
    :func:`~armlab.scoring.tracking.score_tracking`.

    With a start hold h (the path at rest at its start until h,
    :class:`~armlab.paths.pick_place.HeldPath`; h = 0 without one) the tail
    window is [h + D + :data:`SETTLE_S`, end], the same part of the motion as without a
    hold (``max_abs_error_rad``, rms, per joint); the whole run since the first torque
    arrival is [D, end] (``max_abs_error_since_arrival_rad``, per joint, and the
    settling time); the whole run after the hold is [max(h, D), end], once the motion
    has begun and a command can act (``max_abs_error_after_hold_rad``; with h = D^ = D
    the same window); a run that diverged before the tail reports
    ``error_window_reached = False`` and no tail errors. Every figure's window is in
    the record (``*_window_s``). ``status`` is ``"ok"`` only if the tail max |e| is within ``ok_bound`` rad
    (else ``"poor"``; ``"diverged"`` when a watch stopped it); ``stop_reason`` says what
    ended the run.
    """
    delay = built.config["delay_s"]
    hold = float(built.config.get("start_hold_s", 0.0))
    n = run.q_des.shape[1]
    err = run.q_des - run.x[:, :n]
    t = run.t
    start = hold + delay + SETTLE_S
    ok = run.outcome.status == "ok"
    whole = score_tracking(t, err, tail_start=start, whole_start=delay)
    after = score_tracking(t, err, tail_start=start, whole_start=max(hold, delay))
    # a stopped run has no tail figures, even if it stopped inside the tail window
    score = whole if ok else dict.fromkeys(whole)
    reached = bool(ok and score["tail_max_abs_rad"] is not None)
    status, why = tracking_status(run.outcome.status, score["tail_max_abs_rad"], ok_bound)
    left = None if ok else plant_left_bounds_at(built, run)
    if left is None and not ok and run.outcome.watch not in (None, COMMAND_WATCH):
        # a plant watch fired between two logged samples, both within the bounds
        left = float(run.outcome.t_end)
    out = {
        "status": status, "status_reason": why, "ok_bound_rad": float(ok_bound),
        "diverged_at_s": None if ok else float(run.outcome.t_end),
        "divergence_reason": run.outcome.reason,
        "stop_reason": stop_reason(run.outcome, command_watches=(COMMAND_WATCH,),
                                   plant_left_bounds_at_s=left,
                                   plant_error_at_stop_rad=error_at_stop(err)),
        "plant_left_bounds_at_s": left,
        "t_end_s": float(run.outcome.t_end),
        "error_window_s": [start, float(t[-1])] if reached else None,
        "error_window_reached": reached,
        "max_abs_error_rad": score["tail_max_abs_rad"], "rms_error_rad": score["tail_rms_rad"],
        "max_abs_error_per_joint_rad": score["tail_max_abs_per_joint_rad"],
        "max_abs_error_whole_run_rad": float(np.abs(err).max()) if err.size else None,
        "whole_run_window_s": [float(t[0]), float(t[-1])] if t.size else None,
        "start_hold_s": hold,
        "motion_window_s": [hold, hold + float(motion_of(built.handles.path).duration)],
        "after_hold_window_s": after["whole_window_s"],
        "max_abs_error_after_hold_rad": after["whole_max_abs_rad"],
        "max_abs_error_after_hold_per_joint_rad": after["whole_max_abs_per_joint_rad"],
        "since_arrival_window_s": whole["whole_window_s"],
        "max_abs_error_since_arrival_rad": whole["whole_max_abs_rad"],
        "max_abs_error_since_arrival_per_joint_rad": whole["whole_max_abs_per_joint_rad"],
        "settling_time_s": whole["settling_time_s"], "settled": whole["settled"],
        "settling_threshold_rad": whole["settling_threshold_rad"],
        "peak_torque_Nm": (np.abs(run.applied).max(axis=0).tolist()
                           if run.applied.size else None),
        "peak_torque_time_s": (float(run.t_hold[np.abs(run.applied).max(axis=1).argmax()])
                               if run.applied.size else None),
        "first_torque_arrival_s": float(delay),
        "wall_s": float(run.wall_s),
    }
    last = t >= t[-1] - LAST_WINDOW_S - 1e-9 if t.size else t
    out["max_abs_error_last_2s_rad"] = (float(np.abs(err[last]).max())
                                        if ok and t.size else None)
    out["last_2s_window_s"] = ([float(t[last][0]), float(t[-1])] if ok and t.size
                               else None)
    if run.applied.size:
        effort = plant_limits(built)[2]
        out["peak_over_effort_limit"] = bool(np.any(np.abs(run.applied).max(axis=0) > effort))
    if run.prediction.size and delay > 0:
        out["max_prediction_error"] = prediction_error(run, delay, built.config["period_s"])
    return out
