"""The stages of :func:`armlab.diagrams.delay.make_delay_diagram`, one per part of the
loop, each given only its part of the config and the signals it needs.

The order is the loop's: the arm (resolved once), the plant, the robot side's
values, the remote side (kappa with its input line and the robot's local loop, or
the impedance baseline), the actuators, the robot's observer, the sensor and its
output delay; then the prediction (:mod:`armlab.diagrams.delay_prediction`), the
loggers and exported ports (:mod:`armlab.diagrams.delay`). A new part is one config class
(:mod:`armlab.diagrams.delay_parts`) and one stage here (``docs/design.md``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import DiscreteTimeDelay

from armlab.controllers.feedback_linearization import (
    DesiredTrajectorySource,
    FeedbackLinearizingController,
    HeldKappaLaw,
    KappaLaw,
    TrackingGains,
    desired_vector,
)
from armlab.controllers.local_loop import (
    LocalImpedance,
    LocalJointLoop,
    critical_stiffness,
    horizon_damping,
    inertia_scaled_damping,
    local_loop_model,
    robot_model,
)
from armlab.controllers.local_observer import LocalMomentumObserver
from armlab.controllers.robot_encoder import (
    RobotEncoder,
    observer_gain_for_sensing,
    velocity_cutoff,
    velocity_noise,
)
from armlab.diagrams.delay_adaptive import adaptation
from armlab.diagrams.delay_config import DelayConfig
from armlab.diagrams.delay_network import (
    add_network_input,
    add_network_output,
    add_network_reference,
    plan_along_path,
)
from armlab.diagrams.delay_plant import JointMeasurementNoise
from armlab.paths.pick_place import is_seed_path, motion_of
from armlab.errors import ArmlabInputError
from armlab.models.dynamics import ArmDynamics
from armlab.models.perturb import scale_link_masses, with_rotor_inertia
from armlab.models.realistic_plant import rotor_inertia_values
from armlab.models.plant_effects import EncoderSensor, TorqueSaturation


@dataclass
class Arm:
    """The arm, resolved once for every stage: its chain, the remote's nominal model
    (the options' arm without the plant's damping: the realism switches are unknown
    to the remote side), the path and the start pose."""

    chain: object
    nominal: ArmDynamics
    path: object
    q0: np.ndarray

    @property
    def n(self) -> int:
        return self.chain.n


@dataclass
class Robot:
    """The robot side's values before anything is wired: its model, damping gains, the
    torque it adds (gravity, less the observer's converged residual), whether its
    observer runs, and what the line held before t = 0."""

    model: ArmDynamics
    b_loc: np.ndarray
    local: np.ndarray
    r0: np.ndarray
    observer: bool
    u_init: np.ndarray
    stiffness: np.ndarray | None = None
    observer_gain: object = 0.0  # K_I, 1/s: one value or one per joint
    rotor_inertia: np.ndarray | None = None  # what the models carry, kg m^2 (None: none)


@dataclass
class Remote:
    """What the remote stage built: the controller (None for the impedance baseline),
    its model, gains, adaptation, the record of sent torques before t = 0, and the
    initial contents of the input line."""

    controller: object = None
    model: object = None
    gains: object = None
    adaptation: object = None
    record: np.ndarray | None = None
    u_init: np.ndarray | None = None
    looped: bool = False
    predictor: object = None
    preview: float = 0.0
    law: object = None  # kappa's law on the remote model (without adaptation's updates)


@dataclass
class Wires:
    """The builder, the named systems so far, and the loop's signals between stages."""

    builder: DiagramBuilder
    systems: dict = field(default_factory=dict)
    loggers: dict = field(default_factory=dict)
    state: object = None
    commanded: object = None
    actuator: object = None
    arriving: object = None
    measured: object = None
    acted_on: object = None

    def add(self, name: str, system):
        self.systems[name] = self.builder.AddNamedSystem(name, system)
        return self.systems[name]

    def connect(self, source, sink) -> None:
        self.builder.Connect(source, sink)


def resolve_arm(cfg: DelayConfig, path) -> Arm:
    nominal = ArmDynamics(cfg.arm, cfg.options)
    chain = nominal.chain  # the chain the model was built from: the arm loaded once
    path = path or cfg.path(nominal)
    q0 = np.array(path.start if cfg.start.q0 is None else cfg.start.q0, dtype=float)
    if q0.shape != (chain.n,):
        raise ArmlabInputError(f"q0 must have {chain.n} entries, got {q0.size}")
    return Arm(chain, nominal, path, q0)


def _path_poses(path, samples: int = 61) -> list:
    """Poses of the path's motion (its start hold adds none), as
    :func:`~armlab.controllers.local_loop.fastest_local_rate` samples it."""
    motion = motion_of(path)
    return [motion.q(t) for t in np.linspace(0.0, float(motion.duration), int(samples))]


def robot_side(cfg: DelayConfig, arm: Arm, hold: np.ndarray) -> Robot:
    rs = cfg.robot
    rmodel = robot_model(arm.nominal, rs.model_error)
    rotor = None
    if rs.rotor_inertia != 0.0:
        rotor = rotor_inertia_values(rs.rotor_inertia, arm.nominal.effort_limits,
                                     "--model-rotor-inertia")
        rmodel = with_rotor_inertia(rmodel, rotor)
    b_loc = inertia_scaled_damping(rmodel, arm.q0, rs.damping)
    horizon = (cfg.timing.assumed_steps + cfg.timing.output_steps) * cfg.period
    if cfg.remote.kind != "impedance" and cfg.remote.predicts and horizon > 0 and \
            rs.damping > 0 and not is_seed_path(arm.nominal):
        # every local mode settles within the prediction horizon (horizon_damping);
        # Baxter's seed path keeps the per-joint rule, its figures bit for bit
        b_loc = horizon_damping(rmodel, arm.q0, b_loc, horizon, rs.damping,
                                _path_poses(arm.path))
    local = rmodel.gravity(arm.q0) if rs.gravity else np.zeros(arm.n)
    use_obs = bool(rs.observer) and cfg.remote.kind != "impedance"
    r0 = local - hold if use_obs else np.zeros(arm.n)  # the observer converged at rest
    local = local - r0
    u_init = (hold - local) if cfg.start.input == "hold" else np.zeros(arm.n)
    # the local loop's hold on the predicted state: with a remote predictor to send it
    stiff = None
    if cfg.remote.kind != "impedance" and rs.damping > 0 and cfg.remote.predicts and \
            cfg.local_reference_on(is_seed_path(arm.nominal)):
        stiff = critical_stiffness(b_loc, rs.damping)
    return Robot(rmodel, b_loc, local, r0, use_obs, u_init, stiff,
                 _observer_gain(rs, rmodel, arm), rotor)


def _encoder_timing(rs) -> tuple[float, float]:
    """(tick, velocity cutoff) of the robot side's encoders: the part's cutoff, else
    ten damping rates (:func:`~armlab.controllers.robot_encoder.velocity_cutoff`)."""
    tick = 1.0 / rs.sensing.rate
    return tick, rs.sensing.velocity_cutoff or velocity_cutoff(rs.damping, tick)


def _observer_gain(rs, rmodel, arm: Arm):
    """The robot's observer gain: as configured, bounded by what its sensing's noise
    allows (:func:`~armlab.controllers.robot_encoder.observer_gain_for_sensing`)."""
    if rs.sensing is None or not rs.observer or not rs.sensing.observer_bound:
        return float(rs.observer)
    tick, cutoff = _encoder_timing(rs)
    sigma_v = velocity_noise(rs.sensing.resolution, rs.sensing.noise, tick, cutoff)
    rows = np.linalg.norm(rmodel.mass_matrix(arm.q0), axis=1)
    return observer_gain_for_sensing(rs.observer, rows, arm.nominal.effort_limits, sigma_v)


def impedance_gains(cfg: DelayConfig, arm: Arm, robot: Robot) -> tuple:
    """(K, B) of the baseline's joint impedance: K = w^2 m, B = 2 w m, m = diag M_r(q0),
    w the design's rate (damping ratio 1 on every joint, as far as the robot's model
    knows; :class:`~armlab.controllers.local_loop.LocalImpedance`)."""
    rate = float(cfg.remote.rate)
    m = np.diag(robot.model.mass_matrix(arm.q0))
    return rate * rate * m, 2 * rate * m


def impedance_rest(arm: Arm) -> np.ndarray:
    """The path line's content before t = 0: the rest state [q0; 0; 0]."""
    return np.concatenate([arm.q0, np.zeros(2 * arm.n)])


def add_impedance(w: Wires, cfg: DelayConfig, arm: Arm, robot: Robot, tables=None) -> Remote:
    """The baseline: the path sent D^ ahead through the line (or the network's packets),
    tracked by the robot's joint impedance."""
    n = arm.n
    imp = w.add("impedance", LocalImpedance(robot.model, *impedance_gains(cfg, arm, robot)))
    desired = w.add("desired", DesiredTrajectorySource(arm.path, cfg.assumed))
    rest = impedance_rest(arm)
    if tables is not None:
        plan_along_path(cfg.timing, tables, "reference", lambda t: desired_vector(arm.path, t),
                        float(cfg.assumed))
        reference = add_network_reference(w, cfg.timing, tables, desired.get_output_port(),
                                          rest)
    else:
        line = w.add("delay", DiscreteTimeDelay(cfg.period, cfg.timing.steps, 3 * n))
        w.connect(desired.get_output_port(), line.get_input_port())
        reference = line.get_output_port()
    w.connect(reference, imp.GetInputPort("reference"))
    w.connect(robot_state(w, cfg.robot), imp.GetInputPort("state"))
    w.actuator = w.commanded = imp.GetOutputPort("actuator_torque")
    return Remote(u_init=rest)


def _law_on(cfg: DelayConfig, gains):
    def law_on(model):
        law = KappaLaw(model, gains)
        return law if cfg.remote.correction.kind == "seed" else HeldKappaLaw(law, cfg.period)
    return law_on


def kappa_side(cfg: DelayConfig, arm: Arm, robot: Robot) -> tuple:
    """(remote, law, law_on): kappa (3.72) on the remote model (behind the robot's loop
    where there is one; the exact base-parameter model where adaptation is
    ``"exact"``), before anything is wired; ``law_on`` makes the law on another model
    (the BaLSI estimate's)."""
    rm, n = cfg.remote, arm.n
    looped = cfg.robot.looped

    def to_remote(dyn):
        if not looped:
            return dyn
        if robot.rotor_inertia is not None:  # the arm as the robot's loop makes it
            dyn = with_rotor_inertia(dyn, robot.rotor_inertia)
        return local_loop_model(dyn, robot.b_loc, bool(cfg.robot.gravity))

    wrong = arm.nominal
    if rm.model_error != 0.0:
        wrong = scale_link_masses(wrong, 1.0 + float(rm.model_error))
    ad = None
    if cfg.adaptive is not None:
        ad = adaptation(rm.model_error, cfg.plant.payload_kg, arm.chain, arm.nominal,
                        robot.model, to_remote, looped)
    model = ad.exact if (ad is not None and cfg.adaptive.kind == "exact") else to_remote(wrong)
    gains = TrackingGains.of(rm.alpha, rm.beta, n=n)
    law_on = _law_on(cfg, gains)
    record = robot.u_init if rm.initial_record == "line" else model.gravity(arm.q0)
    return Remote(None, model, gains, ad, record, robot.u_init, looped), law_on(model), law_on


def add_kappa(w: Wires, cfg: DelayConfig, arm: Arm, robot: Robot) -> Remote:
    """kappa (3.72) sampled and held (:func:`kappa_side`; the BaLSI estimate's law where
    adaptation is on)."""
    remote, law, law_on = kappa_side(cfg, arm, robot)
    remote.law = law
    ad = remote.adaptation
    balsi = ad is not None and cfg.adaptive.kind == "balsi"
    remote.controller = w.add("controller", FeedbackLinearizingController(
        law, cfg.period, initial_torque=remote.record,
        disturbance=cfg.remote.correction.kind != "seed",
        law_of=(lambda beta: law_on(ad.remote_of(beta))) if balsi else None,
        parameters=ad.model.p if balsi else 0))
    w.commanded = remote.controller.GetOutputPort("commanded_torque")
    return remote


def add_input_line(w: Wires, timing, n: int, tables=None, u_init=None) -> None:
    """The input delay D = N Ts (N - 1 line updates: the module docstring of
    :mod:`armlab.diagrams.delay`); D = 0 connects kappa straight to the robot; with a
    network, the robot's playout buffer (:mod:`armlab.diagrams.delay_network`)."""
    if tables is not None:
        add_network_input(w, timing, tables, n, u_init)
        return
    w.actuator = w.commanded
    if timing.steps > 0:
        line = w.add("delay", DiscreteTimeDelay(timing.period, timing.steps - 1, n))
        w.connect(w.commanded, line.get_input_port())
        w.actuator = line.get_output_port()
    w.arriving = w.actuator  # the remote command as it reaches the robot


def add_robot_sensing(w: Wires, part, arm: Arm) -> None:
    """The robot side's encoders (:class:`~armlab.controllers.robot_encoder.RobotEncoder`)
    when its part senses as firmware does; its loop and observer then read them."""
    if part.sensing is None:
        return
    enc = w.add("robot_encoder", robot_encoder(part, arm))
    w.connect(w.state, enc.get_input_port())


def robot_encoder(part, arm: Arm) -> RobotEncoder:
    """The robot side's encoders of a part that senses (its tick, resolution, noise,
    seed, and the velocity filter's cutoff)."""
    sensing = part.sensing
    tick, cutoff = _encoder_timing(part)
    return RobotEncoder(arm.n, tick, sensing.resolution, sensing.noise, cutoff,
                        sensing.seed, arm.q0)


def robot_state(w: Wires, part):
    """What the robot side reads: its encoders' output, or the plant's exact state."""
    enc = w.systems.get("robot_encoder")
    return w.state if enc is None else enc.get_output_port()


def add_local_loop(w: Wires, part, robot: Robot, n: int, period: float) -> None:
    """The robot's own loop: gravity from its model, damping, the observer's residual,
    and (with a stiffness) the hold on the predicted state that arrives with the
    torque (its line: :func:`add_reference_line`)."""
    if not part.looped:
        return
    loop = w.add("local_loop", LocalJointLoop(robot.model if part.gravity else None,
                                              robot.b_loc, n, compensated=robot.observer,
                                              stiffness=robot.stiffness, period=period))
    w.connect(w.actuator, loop.GetInputPort("torque"))
    w.connect(robot_state(w, part), loop.GetInputPort("state"))
    w.actuator = loop.GetOutputPort("actuator_torque")


def add_actuators(w: Wires, plant_part, arm: Arm, plant) -> None:
    """The actuators: clamped at the effort limits when the plant saturates."""
    if plant_part.saturate:
        sat = w.add("saturation", TorqueSaturation(arm.nominal.effort_limits))
        w.connect(w.actuator, sat.get_input_port())
        w.actuator = sat.get_output_port()
    w.connect(w.actuator, plant.get_actuation_input_port())


def add_local_observer(w: Wires, part, robot: Robot, arm: Arm) -> None:
    """The robot's momentum observer, its residual subtracted by the local loop."""
    if not robot.observer:
        return
    obs = w.add("local_observer", LocalMomentumObserver(robot.model, robot.observer_gain,
                                                        robot.r0, arm.q0))
    w.connect(robot_state(w, part), obs.GetInputPort("state"))
    w.connect(w.actuator, obs.GetInputPort("actuator_torque"))
    w.connect(obs.GetOutputPort("residual"),
              w.systems["local_loop"].GetInputPort("compensation"))


def add_sensor(w: Wires, sensor, timing, arm: Arm, tables=None) -> np.ndarray:
    """The measurement as the remote side gets it: the encoder (or plain noise), then
    the output delay D_o; returns the rest measurement the line starts full of."""
    n, T = arm.n, timing.period
    w.measured = w.state
    block = None
    if sensor.quantize > 0:
        block = EncoderSensor(n, T, sensor.quantize, sensor.noise, sensor.seed)
    elif sensor.noise > 0:
        block = JointMeasurementNoise(n, float(sensor.noise), T, sensor.seed)
    if block is not None:
        w.add("sensor", block)
        w.connect(w.state, block.get_input_port())
        w.measured = block.get_output_port()
    x0 = np.concatenate([arm.q0, np.zeros(n)])
    if tables is not None and timing.output_steps > 0:
        add_network_output(w, timing, tables, n, x0)
    elif timing.output_steps > 0:
        # the controller reads the line's output before the line's own update at t_k,
        # i.e. the sample of t_{k-1} delayed by the line's steps: N_o - 1 steps give
        # x(t_k - D_o) at t_k (a test checks it)
        line = w.add("output_delay", DiscreteTimeDelay(T, timing.output_steps - 1, 2 * n))
        w.connect(w.measured, line.get_input_port())
        w.measured = line.get_output_port()
    return x0
