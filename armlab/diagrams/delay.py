"""The input-delay experiment of Chapter 3 as one Drake diagram.

::

    desired (preview D^) ----------------------------------+
                                                           v
    plant.state -> [noise] -> [predictor] --P(t)--> controller kappa, every Ts, ZOH
                                   ^                       | commanded_torque
                                   +------ sent torque ----+
                                                           v
                              DiscreteTimeDelay (Ts, N - 1 updates)  = delay D = N Ts
                                                           | applied_torque
                                                           v
    MultibodyPlant (the arm, + payload) <- S1 spring (applied_generalized_force)

This is (3.7): X -> predictor -> kappa -> DiscreteTimeDelay -> plant, the predictor
fed the torques the controller sends. Without a predictor kappa acts on X.

Timing. The controller updates at t_k = k Ts and holds tau_k on [t_k, t_{k+1}). A
``DiscreteTimeDelay`` updating at the same instants samples the controller's output
*before* the controller's own update (Drake evaluates all discrete updates of one
instant on the same pre-update context), i.e. it receives tau_{k-1} at t_k; with
``delay_time_steps = N - 1`` it hands tau_k to the plant on [t_{k+N}, t_{k+N+1}), a delay
of exactly D = N Ts. D = 0 connects the controller straight to the plant. The
predictor's output P(t_k) is computed from the same pre-update context
(:mod:`armlab.controllers.predictor_system`), so kappa acts on P(t_k) at t_k.

Input history. What the delay line holds for t < D is a choice the seed leaves
implicit; its robot "remains stationary" until t = D, i.e. it was holding itself
before the run. The default, ``initial_input="hold"``, fills the line (and the
predictor's record of sent torques, and the controller's held output) with the
holding torque G(q(0)) of the *plant* at rest at q(0), so the arm stays put until the
first computed torque arrives. ``"zero"`` fills it with zeros: the arm falls under
gravity for D seconds.

Any serial arm: the plant, the controller's model and the predictor come from the
same :class:`~armlab.models.options.ModelOptions`; the desired path defaults to the
pick-and-place path on Baxter's right arm and to a joint-space quintic inside the
limits on any other arm (:func:`armlab.diagrams.pick_place_path.default_path`).

Loggers (``state``, ``commanded_torque``, ``applied_torque``, ``prediction``) sample
every Ts; ``prediction`` is the state kappa acted on (P(t_k), or X(t_k) without a
predictor). See :mod:`armlab.diagrams.delay_run` for running and scoring.
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import DiscreteTimeDelay, LogVectorOutput

from armlab.controllers.feedback_linearization import (
    DesiredTrajectorySource,
    FeedbackLinearizingController,
    HeldKappaLaw,
    KappaLaw,
    TrackingGains,
)
from armlab.controllers.local_loop import (
    LocalImpedance,
    LocalJointLoop,
    critical_stiffness,
    inertia_scaled_damping,
    local_loop_model,
    robot_model,
)
from armlab.controllers.local_observer import LocalMomentumObserver
from armlab.controllers.observer_predictor import ObserverPredictor
from armlab.controllers.predictor import make_predictor
from armlab.controllers.predictor_system import PredictorSystem
from armlab.diagrams.built import BuiltDiagram
from armlab.diagrams.delay_adaptive import adaptation, add_identifier
from armlab.diagrams.delay_config import (
    DEFAULT_PERIOD,
    SWITCHES,
    DelayConfig,
    delay_path,
    delay_steps,
)
from armlab.diagrams.delay_plant import (
    add_reference_line,
    stiff_substeps,
    PAYLOAD_RADIUS,
    JointMeasurementNoise,
    add_payload,
    add_plant,
    plant_holding_torque,
)
from armlab.diagrams.pick_place_path import is_seed_path, start_hold_of
from armlab.errors import ArmlabInputError
from armlab.models.arm import load_arm
from armlab.models.dynamics import ArmDynamics
from armlab.models.perturb import scale_link_masses
from armlab.models.plant_effects import EncoderSensor, TorqueSaturation

__all__ = ["DEFAULT_PERIOD", "DelayConfig", "JointMeasurementNoise", "PAYLOAD_RADIUS",
           "add_payload", "delay_path", "delay_steps", "make_delay_diagram",
           "plant_holding_torque"]


def _remote_model(cfg: DelayConfig, nominal: ArmDynamics) -> ArmDynamics:
    model = nominal
    if cfg.model_error != 0.0:
        model = scale_link_masses(model, 1.0 + float(cfg.model_error))
    return model


def make_delay_diagram(config: DelayConfig, path=None) -> BuiltDiagram:
    """Build the delayed closed loop of Chapter 3 (module docstring) with the switches
    of the config's design.

    Args:
        config: the loop's parts and parameters (:class:`DelayConfig`).
        path: the desired path (``q``, ``sample``, ``start``, ``duration``; default
            :func:`armlab.diagrams.delay_config.delay_path` for the arm).

    Returns:
        A :class:`~armlab.diagrams.built.BuiltDiagram` with systems ``plant``,
        ``controller`` (or ``impedance``), ``desired``, and as configured
        ``predictor``, ``delay``, ``local_loop``, ``local_observer``, ``saturation``,
        ``friction``, ``sensor``, ``output_delay``, ``s1_spring``; loggers ``state``,
        ``commanded_torque``, ``applied_torque``, ``prediction`` (and
        ``disturbance_estimate``); exported outputs ``state``, ``commanded_torque``,
        ``applied_torque`` (and ``predicted_state``); handles ``path`` (with its start hold), ``q0``,
        ``holding_torque``, ``initial_input``, ``model`` (the remote model),
        ``robot_model``, ``chain``, ``gains``, ``local_damping_Nms``.
    """
    if not isinstance(config, DelayConfig):
        raise ArmlabInputError(f"make_delay_diagram takes a DelayConfig, got "
                               f"{type(config).__name__}")
    cfg = config.resolved()
    T = cfg.period
    chain = load_arm(cfg.arm, cfg.options)
    # the remote never models the plant's own damping: the controller's model is the
    # options' arm without it (the realism switches are unknown to the remote side)
    nominal = ArmDynamics(cfg.arm, cfg.options)
    path = path or delay_path(cfg, nominal)
    n = chain.n
    q0 = np.array(path.start if cfg.q0 is None else cfg.q0, dtype=float)
    if q0.shape != (n,):
        raise ArmlabInputError(f"q0 must have {n} entries, got {q0.size}")
    N, N_hat, N_o = cfg.steps, cfg.assumed_steps, cfg.output_steps
    systems: dict = {}
    builder = DiagramBuilder()
    plant = add_plant(builder, cfg, chain, systems)
    state = plant.get_state_output_port()
    hold = plant_holding_torque(plant, q0, chain, cfg.options)

    rmodel = robot_model(nominal, cfg.robot_model_error)
    b_loc = inertia_scaled_damping(rmodel, q0, cfg.local_damping)
    local = rmodel.gravity(q0) if cfg.local_gravity else np.zeros(n)
    use_obs = bool(cfg.local_observer) and cfg.design != "impedance"
    r0 = local - hold if use_obs else np.zeros(n)  # the observer converged at rest
    local = local - r0
    u_init = (hold - local) if cfg.initial_input == "hold" else np.zeros(n)

    # the local loop's hold on the predicted state: with a remote predictor to send it
    stiff = None
    if cfg.design != "impedance" and cfg.local_damping > 0 and \
            (cfg.correction != "seed" or cfg.predictor != "none") and \
            cfg.local_reference_on(is_seed_path(nominal)):
        stiff = critical_stiffness(b_loc, cfg.local_damping)
    controller = predictor = line = ad = None
    if cfg.design == "impedance":
        w = float(cfg.impedance_rate)
        m = np.diag(rmodel.mass_matrix(q0))
        imp = builder.AddNamedSystem("impedance", LocalImpedance(rmodel, w * w * m, 2 * w * m))
        desired = builder.AddNamedSystem("desired", DesiredTrajectorySource(path, cfg.assumed))
        line = builder.AddNamedSystem("delay", DiscreteTimeDelay(T, N, 3 * n))
        builder.Connect(desired.get_output_port(), line.get_input_port())
        builder.Connect(line.get_output_port(), imp.GetInputPort("reference"))
        builder.Connect(state, imp.GetInputPort("state"))
        actuator = commanded = imp.GetOutputPort("actuator_torque")
        u_init = np.concatenate([q0, np.zeros(2 * n)])
        systems.update(impedance=imp, delay=line, desired=desired)
    else:
        looped = bool(cfg.local_gravity or cfg.local_damping > 0)

        def to_remote(dyn):
            return local_loop_model(dyn, b_loc, bool(cfg.local_gravity)) if looped else dyn

        ad = None
        if cfg.adaptive != "none":
            ad = adaptation(cfg, chain, nominal, rmodel, to_remote, looped)
            remote = ad.exact if cfg.adaptive == "exact" else to_remote(
                _remote_model(cfg, nominal))
        else:
            remote = to_remote(_remote_model(cfg, nominal))
        gains = TrackingGains.of(cfg.alpha, cfg.beta, n=n)

        def law_on(model):
            law = KappaLaw(model, gains)
            return law if cfg.correction == "seed" else HeldKappaLaw(law, T)

        record = u_init if cfg.initial_record == "line" else remote.gravity(q0)
        balsi = cfg.adaptive == "balsi"
        controller = builder.AddNamedSystem("controller", FeedbackLinearizingController(
            law_on(remote), T, initial_torque=record, disturbance=cfg.correction != "seed",
            law_of=(lambda beta: law_on(ad.remote_of(beta))) if balsi else None,
            parameters=ad.model.p if balsi else 0))
        commanded = controller.GetOutputPort("commanded_torque")
        if N > 0:
            line = builder.AddNamedSystem("delay", DiscreteTimeDelay(T, N - 1, n))
            builder.Connect(commanded, line.get_input_port())
            systems["delay"] = line
            actuator = line.get_output_port()
        else:
            actuator = commanded
        arriving = actuator  # the remote command as it reaches the robot
        if cfg.local_gravity or cfg.local_damping > 0:
            loop = builder.AddNamedSystem("local_loop", LocalJointLoop(
                rmodel if cfg.local_gravity else None, b_loc, n, compensated=use_obs,
                stiffness=stiff, period=T))
            builder.Connect(actuator, loop.GetInputPort("torque"))
            builder.Connect(state, loop.GetInputPort("state"))
            actuator = loop.GetOutputPort("actuator_torque")
            systems["local_loop"] = loop
    if cfg.saturate:
        sat = builder.AddNamedSystem("saturation", TorqueSaturation(nominal.effort_limits))
        builder.Connect(actuator, sat.get_input_port())
        actuator = sat.get_output_port()
        systems["saturation"] = sat
    builder.Connect(actuator, plant.get_actuation_input_port())
    if use_obs:
        obs = builder.AddNamedSystem("local_observer", LocalMomentumObserver(
            rmodel, float(cfg.local_observer), r0, q0))
        builder.Connect(state, obs.GetInputPort("state"))
        builder.Connect(actuator, obs.GetInputPort("actuator_torque"))
        builder.Connect(obs.GetOutputPort("residual"),
                        systems["local_loop"].GetInputPort("compensation"))
        systems["local_observer"] = obs

    # the measurement, as the remote side gets it
    measured = state
    sensor = None
    if cfg.quantize > 0:
        sensor = EncoderSensor(n, T, cfg.quantize, cfg.noise, cfg.seed)
    elif cfg.noise > 0:
        sensor = JointMeasurementNoise(n, float(cfg.noise), T, cfg.seed)
    if sensor is not None:
        builder.AddNamedSystem("sensor", sensor)
        builder.Connect(state, sensor.get_input_port())
        measured = sensor.get_output_port()
        systems["sensor"] = sensor
    x0 = np.concatenate([q0, np.zeros(n)])
    if N_o > 0:
        # the controller reads the line's output before the line's own update at t_k,
        # i.e. the sample of t_{k-1} delayed by the line's steps: N_o - 1 steps give
        # x(t_k - D_o) at t_k (a test checks it)
        odelay = builder.AddNamedSystem("output_delay", DiscreteTimeDelay(T, N_o - 1, 2 * n))
        builder.Connect(measured, odelay.get_input_port())
        measured = odelay.get_output_port()
        systems["output_delay"] = odelay

    acted_on = measured
    preview = 0.0
    if controller is not None:
        horizon = N_hat + N_o
        roll_sub, prior_sub = stiff_substeps(cfg, remote, b_loc, path)

        def scheme_on(model):
            if cfg.correction == "seed":
                return make_predictor(cfg.predictor, model, T, horizon,
                                      method=cfg.predictor_method, substeps=roll_sub,
                                      resync=cfg.predictor_resync,
                                      backend=cfg.predictor_backend)
            return ObserverPredictor(
                model, T, horizon, correction=cfg.correction,
                observer_rate=cfg.observer_rate, disturbance_rate=cfg.disturbance_rate,
                disturbance_order=cfg.disturbance_order, integral_gain=cfg.integral_gain,
                initial_disturbance=remote.gravity(q0) - record,
                substeps=roll_sub or 1, prior_substeps=prior_sub)

        scheme = None
        if cfg.correction != "seed" or cfg.predictor != "none":
            scheme = scheme_on(remote)
        if scheme is not None:
            predictor = builder.AddNamedSystem("predictor", PredictorSystem(
                scheme, T, x0, record,
                scheme_of=(lambda beta: scheme_on(ad.remote_of(beta))) if balsi else None,
                parameters=ad.model.p if balsi else 0))
            builder.Connect(measured, predictor.GetInputPort("measured_state"))
            builder.Connect(commanded, predictor.GetInputPort("sent_torque"))
            acted_on = predictor.GetOutputPort("predicted_state")
            if cfg.correction != "seed":
                builder.Connect(predictor.GetOutputPort("disturbance_estimate"),
                                controller.GetInputPort("disturbance"))
            systems["predictor"] = predictor
            if stiff is not None:
                add_reference_line(builder, predictor, systems["local_loop"], N, T, systems)
        builder.Connect(acted_on, controller.GetInputPort("state"))
        # the horizon runs from the measured instant t_k - D_o to the torque's arrival
        # t_k + D^: kappa aims at the path D^ (not D_o + D^) ahead
        preview = cfg.preview if cfg.preview is not None else (
            cfg.assumed if scheme is not None else 0.0)
        desired = builder.AddNamedSystem("desired", DesiredTrajectorySource(path, preview))
        builder.Connect(desired.get_output_port(), controller.GetInputPort("desired"))
        if balsi:
            ident = add_identifier(builder, cfg, chain, ad,
                                   arriving if looped else actuator, measured, path, systems)
            theta = ident.GetOutputPort("theta_hat")
            builder.Connect(theta, controller.GetInputPort("theta_hat"))
            if predictor is not None:
                builder.Connect(theta, predictor.GetInputPort("theta_hat"))
        systems.update(controller=controller, desired=desired)

    loggers = {}
    ports = [("state", state), ("commanded_torque", commanded), ("applied_torque", actuator)]
    if controller is not None:
        ports.append(("prediction", acted_on))
    if predictor is not None and cfg.correction != "seed":
        ports.append(("disturbance_estimate",
                      predictor.GetOutputPort("disturbance_estimate")))
    if "identifier" in systems:
        ports.append(("theta_hat", systems["identifier"].GetOutputPort("theta_hat")))
    for name, port in ports:
        log = LogVectorOutput(port, builder, T)
        log.set_name(f"{name}_log")
        loggers[name] = log
    builder.ExportOutput(state, "state")
    builder.ExportOutput(commanded, "commanded_torque")
    builder.ExportOutput(actuator, "applied_torque")
    if predictor is not None:
        builder.ExportOutput(predictor.GetOutputPort("predicted_state"), "predicted_state")
    diagram = builder.Build()
    diagram.set_name("delay_experiment")
    handles = {"path": path, "q0": q0, "holding_torque": hold, "initial_input": u_init,
               "model": remote if controller is not None else rmodel, "robot_model": rmodel,
               "chain": chain, "gains": None if controller is None else gains,
               "local_damping_Nms": b_loc, "measurement_initial": x0,
               "adaptation": ad}
    built = BuiltDiagram(diagram, systems, loggers, handles, set_initial=_set_initial)
    built.config = {
        "delay_s": float(cfg.delay), "delay_steps": N, "period_s": float(T),
        "start_hold_s": start_hold_of(path),
        "assumed_delay_s": float(cfg.assumed), "assumed_delay_steps": N_hat,
        "output_delay_s": float(cfg.output_delay), "output_delay_steps": N_o,
        "predictor": ("none" if controller is None
                      else cfg.predictor if cfg.correction == "seed" else "rollout"),
        "predictor_scheme": None if predictor is None else predictor.describe(),
        "preview_s": float(preview), "gains": None if controller is None else gains.describe(),
        "model_error": float(cfg.model_error), "payload_kg": float(cfg.payload_kg),
        "noise_rad": float(cfg.noise), "seed": int(cfg.seed),
        "initial_input": cfg.initial_input, "plant_time_step_s": float(cfg.plant_time_step),
        "model_options": chain.options_record(cfg.options), "arm": chain.describe(),
        "holding_torque_Nm": hold.tolist(), "initial_input_Nm": np.asarray(u_init).tolist(),
        "design": cfg.design, "robot_model_error": float(cfg.robot_model_error),
        "plant": cfg.plant_switches(),
        "switches": {k: getattr(cfg, k) for k in SWITCHES},
        "local_damping_Nms": b_loc.tolist(),
        "local_stiffness_Nm_rad": None if stiff is None else stiff.tolist(),
        "adaptive": cfg.adaptive,
        "adaptive_period_s": float(cfg.adaptive_period) if cfg.adaptive == "balsi" else None,
        "base_parameters": ad.model.p if ad is not None else None,
    }
    return built


def _set_initial(built: BuiltDiagram, ctx) -> None:
    """The arm at rest at q0, the delay line full of its initial input (what was sent
    before t = 0), the output delay line full of the rest measurement, the robot's
    observer converged at rest, the encoder's last reading error at rest."""
    q0 = built.handles["q0"]
    plant = built.plant
    pctx = plant.GetMyMutableContextFromRoot(ctx)
    plant.SetPositions(pctx, q0)
    plant.SetVelocities(pctx, np.zeros(q0.size))
    x0 = np.concatenate([q0, np.zeros(q0.size)])
    for name, value in (("delay", built.handles["initial_input"]),
                        ("output_delay", built.handles["measurement_initial"]),
                        ("reference_delay", x0)):
        line = built.systems.get(name)
        if line is not None:
            lctx = line.GetMyMutableContextFromRoot(ctx)
            blocks = lctx.get_discrete_state_vector().size() // value.size
            lctx.SetDiscreteState(np.tile(value, blocks))
    obs = built.systems.get("local_observer")
    if obs is not None:
        obs.GetMyMutableContextFromRoot(ctx).SetContinuousState(obs.initial_xi)
    sensor = built.systems.get("sensor")
    if isinstance(sensor, EncoderSensor):
        sensor.GetMyMutableContextFromRoot(ctx).SetDiscreteState(
            sensor.initial_reading_error(q0))
