"""The delayed closed loop of Chapter 3 with each robustness ingredient a named switch.

    path --(preview D^)--> desired ------------------------------+
                                                                 v
    plant.state -> [encoder: noise, quantization] -> [output delay D_o] -> remote controller
                                                                 | commanded_torque (only torque
                                                                 v  crosses the network)
                                                      DiscreteTimeDelay (D)
                                                                 v
               robot side: [local gravity compensation G_r(q) + damping -b qd]
                                                                 v
                                       [saturation at the effort limits]
                                                                 v
    MultibodyPlant (+ payload) <- S1 spring + [friction b_f qd + c tanh(qd / v_eps)]

Designs (:data:`DESIGNS`; every field of :class:`RobustDelayConfig` left None takes the
design's value, so a design is a preset of switches):

* ``"seed"``: the current diagram (:func:`armlab.diagrams.delay.make_delay_diagram`,
  roll-out predictor): everything through the delay, the remote model with gravity,
  the predictor's record of sent torques equal to the line.
* ``"robust"``: the recommended combination (see :data:`ROBUST` and the README note of
  issue 11): local gravity compensation from the robot's own model, inertia-scaled
  local damping, the remote model of that local loop, an extended-state observer
  correcting the roll-out and cancelling the estimated disturbance, gains designed by
  :mod:`armlab.controllers.predictor_analysis`.
* ``"impedance"``: the honest baseline, no torque across the delay: the path sent one
  delay ahead, tracked by a local joint impedance (:class:`LocalImpedance`).

Initial delay line (issue item 5). ``initial_input="hold"``: the line holds, for t < D,
the torque that keeps the *plant* (with its payload) at rest at q0, less what the local
loop adds: the robot was holding itself before the remote loop took over, so the first
D seconds are not the controller's. ``initial_record`` says what the controller
believes was sent: ``"line"`` (the default: it knows the holding torque, e.g. as the
robot reports it) or ``"model"`` (the torque that holds its *model* at rest). With
``"line"`` and an unknown payload, the seed's predictor cannot explain that torque
and its prediction runs away before any of its torques arrive (the 0.96 s
divergence of the issue); the observer designs start their disturbance estimate at
exactly the unexplained part, d^(0) = the model's holding torque - the held one, so
the model explains the rest state and a run is judged on the controller from t = 0.
``"model"`` instead hides the payload until t = D, when the held torque is replaced
by computed ones: the arm then falls under the unknown torque for a whole delay
before any correction can arrive (about 1 rad at 1 kg), whatever the controller.
"""

from __future__ import annotations

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Adder, DiscreteTimeDelay, LogVectorOutput

from armlab.controllers.feedback_linearization import (
    DesiredTrajectorySource,
    FeedbackLinearizingController,
    KappaLaw,
    TrackingGains,
)
from armlab.controllers.gravity_regressor import PathGravityEstimator
from armlab.controllers.local_observer import LocalMomentumObserver
from armlab.controllers.local_loop import (
    LocalImpedance,
    LocalJointLoop,
    inertia_scaled_damping,
    local_loop_model,
    robot_model,
)
from armlab.controllers.predictor import make_predictor
from armlab.controllers.robust_predictor import HeldKappaLaw, RobustPredictorController
from armlab.diagrams.built import BuiltDiagram
from armlab.diagrams.delay import (
    JointMeasurementNoise,
    add_payload,
    delay_steps,
    plant_holding_torque,
)
from armlab.diagrams.robust_config import (  # noqa: F401  (re-exported)
    DESIGNS,
    IMPEDANCE,
    PRESETS,
    ROBUST,
    SEED,
    RobustDelayConfig,
    check_config,
)
from armlab.errors import ArmlabInputError
from armlab.models.baxter import add_baxter, arm_indices
from armlab.models.dynamics import ArmDynamics
from armlab.models.options import ModelOptions
from armlab.models.perturb import scale_link_masses
from armlab.models.plant_effects import EncoderSensor, JointFriction, TorqueSaturation
from armlab.models.spring import S1Spring


def make_robust_delay_diagram(config: RobustDelayConfig | None = None, *, path=None,
                              options: ModelOptions | None = None,
                              arm: str = "right") -> BuiltDiagram:
    """Build the delayed loop of ``config`` (module docstring); a BuiltDiagram with
    systems ``plant``, ``controller`` (or ``impedance``), ``delay_line``, ``local_loop``,
    ``joint_sensor``, ``output_delay``, ``friction``, ``saturation`` (those present),
    loggers ``state``, ``commanded_torque``, ``applied_torque``, ``prediction`` (and
    ``disturbance_estimate``), handles ``path``, ``q0``, ``holding_torque``,
    ``initial_input``, ``remote_model``, ``robot_model``, ``local_damping_Nms``."""
    from armlab.diagrams.pick_place_path import PickPlacePath

    cfg = (config or RobustDelayConfig()).resolved()
    check_config(cfg)
    options = options or ModelOptions()
    T = cfg.period
    N = delay_steps("delay", cfg.delay, T)
    D_hat = cfg.delay if cfg.assumed_delay is None else cfg.assumed_delay
    N_hat = delay_steps("assumed delay", D_hat, T)
    N_o = delay_steps("output delay", cfg.output_delay, T)
    if N == 0 or N_hat + N_o == 0:
        raise ArmlabInputError("the robust delay diagram needs a delay of at least one period")
    path = path or PickPlacePath()
    q0 = np.array(path.start, dtype=float)
    n = q0.size
    systems = {}

    builder = DiagramBuilder()
    plant = builder.AddNamedSystem("plant", MultibodyPlant(0.0))
    instance = add_baxter(plant, arm, options.with_(damping=bool(cfg.damping)))
    if cfg.payload_kg > 0:
        add_payload(plant, arm, float(cfg.payload_kg), instance)
    plant.Finalize()
    idx = arm_indices(plant, arm)
    if not np.array_equal(idx.position_indices, np.arange(n)):
        raise ArmlabInputError("the delay diagram expects one arm in joint order S0...W2")
    systems["plant"] = plant
    state = plant.get_state_output_port()
    forces = []
    if options.spring is not None:
        s1 = idx.joint_names.index(f"{arm}_s1")
        spring = builder.AddNamedSystem("s1_spring", S1Spring(options.spring, n, n, [s1], [s1]))
        builder.Connect(state, spring.get_input_port())
        forces.append(spring.get_output_port())
    if cfg.friction[0] > 0 or cfg.friction[1] > 0:
        fric = builder.AddNamedSystem("friction", JointFriction(n, *cfg.friction))
        builder.Connect(state, fric.get_input_port())
        forces.append(fric.get_output_port())
        systems["friction"] = fric
    if len(forces) == 1:
        builder.Connect(forces[0], plant.get_applied_generalized_force_input_port())
    elif forces:
        add = builder.AddNamedSystem("generalized_forces", Adder(len(forces), n))
        for i, f in enumerate(forces):
            builder.Connect(f, add.get_input_port(i))
        builder.Connect(add.get_output_port(), plant.get_applied_generalized_force_input_port())

    nominal = ArmDynamics(arm, options)
    rmodel = robot_model(nominal, cfg.robot_model_error)
    shaped = cfg.local_damping_shape == "inertia"
    rate = float(cfg.local_damping) if shaped else 0.0
    b_loc = np.zeros(n) if shaped else inertia_scaled_damping(rmodel, q0, cfg.local_damping)
    hold = plant_holding_torque(plant, q0, options, arm)
    local = rmodel.gravity(q0) if cfg.local_gravity else np.zeros(n)
    use_obs = bool(cfg.local_observer) and cfg.design != "impedance"
    if use_obs:
        if not cfg.local_gravity:
            raise ArmlabInputError("the local observer works with local gravity compensation")
        # converged on the arm at rest before t = 0: it explains the held torque
        r0 = local - hold
        local = local - r0
    line_init = (hold - local) if cfg.initial_input == "hold" else np.zeros(n)

    # the robot side: what reaches the actuators
    if cfg.design == "impedance":
        w = float(cfg.impedance_rate)
        m = np.diag(rmodel.mass_matrix(q0))
        imp = builder.AddNamedSystem("impedance", LocalImpedance(rmodel, w * w * m, 2 * w * m))
        src = builder.AddNamedSystem("desired", DesiredTrajectorySource(path, D_hat))
        line = builder.AddNamedSystem("delay_line", DiscreteTimeDelay(T, N, 3 * n))
        builder.Connect(src.get_output_port(), line.get_input_port())
        builder.Connect(line.get_output_port(), imp.GetInputPort("reference"))
        builder.Connect(state, imp.GetInputPort("state"))
        actuator = imp.GetOutputPort("actuator_torque")
        line_init = np.concatenate([q0, np.zeros(2 * n)])
        systems.update(impedance=imp, delay_line=line, desired=src)
        commanded = actuator
        controller = None
    else:
        line = builder.AddNamedSystem("delay_line", DiscreteTimeDelay(T, N - 1, n))
        systems["delay_line"] = line
        actuator = line.get_output_port()
        if cfg.local_gravity or cfg.local_damping > 0:
            loop = builder.AddNamedSystem("local_loop", LocalJointLoop(
                rmodel if cfg.local_gravity else None, b_loc, n, damping_rate=rate,
                damping_model=rmodel, compensated=use_obs))
            builder.Connect(line.get_output_port(), loop.GetInputPort("torque"))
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
        builder.AddNamedSystem("joint_sensor", sensor)
        builder.Connect(state, sensor.get_input_port())
        measured = sensor.get_output_port()
        systems["joint_sensor"] = sensor
    x0 = np.concatenate([q0, np.zeros(n)])
    if N_o > 0:
        # the controller reads the line's output before the line's own update at t_k,
        # i.e. the sample of t_{k-1} delayed by the line's steps: N_o - 1 steps give
        # x(t_k - D_o) at t_k (a test checks it)
        odelay = builder.AddNamedSystem("output_delay", DiscreteTimeDelay(T, N_o - 1, 2 * n))
        builder.Connect(measured, odelay.get_input_port())
        measured = odelay.get_output_port()
        systems["output_delay"] = odelay

    remote = None
    if cfg.design != "impedance":
        remote = scale_link_masses(nominal, 1.0 + cfg.model_error) if cfg.model_error \
            else nominal
        if cfg.local_gravity or not shaped:
            remote = local_loop_model(remote, b_loc, bool(cfg.local_gravity))
        gains = TrackingGains.of(cfg.alpha, cfg.beta)
        law = KappaLaw(remote, gains)
        record = line_init if cfg.initial_record == "line" else _model_holding(remote, q0)
        if cfg.correction == "seed" and rate > 0:
            raise ArmlabInputError("the seed's predictor cannot model an inertia-shaped "
                                   "local damping; use local_damping_shape='diagonal'")
        if cfg.correction == "seed":
            scheme = make_predictor("rollout", remote, T, N_hat + N_o, method=cfg.method,
                                    substeps=cfg.substeps)
            controller = FeedbackLinearizingController(law, T, initial_torque=record,
                                                       predictor=scheme, initial_state=x0)
        else:
            controller = RobustPredictorController(
                HeldKappaLaw(law, T, rate), T, N_hat + N_o, correction=cfg.correction,
                observer_rate=cfg.observer_rate, integral_gain=cfg.integral_gain,
                disturbance_rate=cfg.disturbance_rate,
                disturbance_order=cfg.disturbance_order, damping_rate=rate,
                initial_disturbance=_model_holding(remote, q0) - record,
                regressor=(PathGravityEstimator(nominal, path, T, N_hat + N_o,
                                                cfg.disturbance_rate)
                           if cfg.gravity_regressor else None),
                output_steps=N_o,
                initial_torque=record, initial_state=x0, method=cfg.method,
                substeps=cfg.substeps)
        builder.AddNamedSystem("controller", controller)
        src = builder.AddNamedSystem("desired", DesiredTrajectorySource(path, D_hat))
        builder.Connect(src.get_output_port(), controller.GetInputPort("desired"))
        builder.Connect(measured, controller.GetInputPort("state"))
        builder.Connect(controller.GetOutputPort("commanded_torque"), line.get_input_port())
        commanded = controller.GetOutputPort("commanded_torque")
        systems.update(controller=controller, desired=src)

    loggers = {}
    ports = [("state", state), ("commanded_torque", commanded), ("applied_torque", actuator)]
    if controller is not None:
        ports.append(("prediction", controller.GetOutputPort("prediction")))
        if cfg.correction not in ("seed",):
            ports.append(("disturbance_estimate",
                          controller.GetOutputPort("disturbance_estimate")))
    for name, port in ports:
        log = LogVectorOutput(port, builder, T)
        log.set_name(f"{name}_log")
        loggers[name] = log
    diagram = builder.Build()
    diagram.set_name("robust_delay_experiment")

    config = cfg.describe()
    config.update({
        "delay_s": float(cfg.delay), "delay_steps": N, "assumed_delay_s": float(D_hat),
        "assumed_delay_steps": N_hat, "output_delay_s": float(cfg.output_delay),
        "output_delay_steps": N_o, "period_s": float(T),
        "plant": {"damping": bool(cfg.damping), "friction": list(cfg.friction),
                  "saturate": bool(cfg.saturate), "quantize_rad": float(cfg.quantize)},
        "local_damping_Nms": b_loc.tolist(), "holding_torque_Nm": hold.tolist(),
        "initial_input_Nm": np.asarray(line_init).tolist(),
        "controller": (controller.describe() if hasattr(controller, "describe")
                       else ({"correction": "seed"} if controller is not None else None)),
        "plant_time_step_s": 0.0, "model_options": options.describe(),
    })
    handles = {"path": path, "q0": q0, "holding_torque": hold, "initial_input": line_init,
               "remote_model": remote, "robot_model": rmodel, "local_damping_Nms": b_loc,
               "measurement_initial": x0}
    return BuiltDiagram(diagram, systems, loggers, handles, config, set_initial=_set_initial)


def _model_holding(dyn, q0) -> np.ndarray:
    """The torque that holds ``dyn`` at rest at q0 (zero for the local-loop model)."""
    return dyn.gravity(q0)


def _set_initial(built: BuiltDiagram, root) -> None:
    """The arm at rest at q0, the delay line full of its initial input, the output
    delay line full of the rest measurement, the encoder's last reading error at rest."""
    plant, q0 = built.plant, built.handles["q0"]
    pctx = plant.GetMyMutableContextFromRoot(root)
    plant.SetPositions(pctx, q0)
    plant.SetVelocities(pctx, np.zeros(q0.size))
    lines = (("delay_line", built.handles["initial_input"]),
             ("output_delay", built.handles["measurement_initial"]))
    for name, value in lines:
        if name in built.systems:
            sys = built.systems[name]
            lctx = sys.GetMyMutableContextFromRoot(root)
            blocks = lctx.get_discrete_state_vector().size() // value.size
            lctx.SetDiscreteState(np.tile(value, blocks))
    obs = built.systems.get("local_observer")
    if obs is not None:
        obs.GetMyMutableContextFromRoot(root).SetContinuousState(obs.initial_xi)
    sensor = built.systems.get("joint_sensor")
    if isinstance(sensor, EncoderSensor):
        sensor.GetMyMutableContextFromRoot(root).SetDiscreteState(
            sensor.initial_reading_error(q0))
