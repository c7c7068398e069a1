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

import math

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import SpatialInertia
from pydrake.systems.framework import BasicVector, DiagramBuilder, LeafSystem
from pydrake.systems.primitives import DiscreteTimeDelay, LogVectorOutput

from armlab.controllers.feedback_linearization import (
    DEFAULT_ALPHA,
    DEFAULT_BETA,
    DesiredTrajectorySource,
    FeedbackLinearizingController,
    KappaLaw,
    TrackingGains,
)
from armlab.controllers.predictor import make_predictor
from armlab.controllers.predictor_system import PredictorSystem
from armlab.diagrams.built import BuiltDiagram
from armlab.diagrams.delay_config import DEFAULT_PERIOD, DelayConfig, delay_steps
from armlab.diagrams.pick_place_path import default_path
from armlab.errors import ArmlabInputError
from armlab.models.arm import ArmChain, load_arm
from armlab.models.dynamics import ArmDynamics
from armlab.models.options import ModelOptions
from armlab.models.perturb import scale_link_masses
from armlab.models.plant import add_arm, add_s1_springs, arm_indices
from armlab.models.spring import spring_gravity_term

__all__ = ["DEFAULT_PERIOD", "DelayConfig", "JointMeasurementNoise", "PAYLOAD_RADIUS",
           "add_payload", "delay_steps", "make_delay_diagram", "plant_holding_torque"]


class JointMeasurementNoise(LeafSystem):
    """Measured [q; qd] = true + noise, drawn per control period (seeded).

    Joint angles get independent Gaussian noise n_k of std ``sigma`` rad, redrawn at
    each sample t_k and held. Baxter's joint velocities are differences of angle
    readings, so the velocity reading carries (n_k - n_{k-1}) / Ts on top of the true
    velocity (std sqrt(2) sigma / Ts). n_k comes from NumPy's generator seeded with
    (seed, k): the same seed gives the same bytes, whatever the simulation steps.

    Ports:
        state (input, 2n): the plant's state.
        measured_state (output, 2n): what the controller reads.
    """

    def __init__(self, n: int, sigma: float, period: float, seed: int = 0):
        super().__init__()
        if not math.isfinite(sigma) or sigma < 0:
            raise ArmlabInputError(f"noise must be a finite number >= 0 rad, got {sigma!r}")
        self._n, self._sigma, self._period, self._seed = n, float(sigma), period, int(seed)
        self.DeclareVectorInputPort("state", 2 * n)
        self.DeclareVectorOutputPort("measured_state", BasicVector(2 * n), self._calc)

    def angle_noise(self, k: int) -> np.ndarray:
        if k < 0 or self._sigma == 0.0:
            return np.zeros(self._n)
        return self._sigma * np.random.default_rng([self._seed, k]).standard_normal(self._n)

    def _calc(self, context, output):
        x = self.get_input_port(0).Eval(context)
        k = int(math.floor(context.get_time() / self._period + 1e-9))
        nk, nk1 = self.angle_noise(k), self.angle_noise(k - 1)
        output.SetFromVector(np.concatenate([x[:self._n] + nk,
                                             x[self._n:] + (nk - nk1) / self._period]))


#: Radius of the payload sphere, m (a small object held at the end effector).
PAYLOAD_RADIUS = 0.03


def add_payload(plant: MultibodyPlant, chain: ArmChain, mass: float, instance) -> None:
    """A solid sphere centred on the chain's end effector (Baxter: the gripper
    endpoint), unknown to every model."""
    body = plant.AddRigidBody("payload", instance,
                              SpatialInertia.SolidSphereWithMass(mass, PAYLOAD_RADIUS))
    plant.WeldFrames(plant.GetFrameByName(chain.end_effectors[0], instance),
                     body.body_frame())


def plant_holding_torque(plant, q0, chain: ArmChain, options: ModelOptions) -> np.ndarray:
    """Actuator torque that holds the plant (links, payload, S1 spring) at rest at q0."""
    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, q0)
    g = -plant.CalcGravityGeneralizedForces(ctx)  # tau_g is the force; G = -tau_g
    if options.spring is not None:
        for name in chain.spring_joints:
            j = plant.GetJointByName(name)
            g[j.velocity_start()] += spring_gravity_term(q0[j.position_start()],
                                                         options.spring)
    return g


def _controller_model(config: DelayConfig) -> ArmDynamics:
    model = ArmDynamics(config.arm, config.options)
    if config.model_error != 0.0:
        model = scale_link_masses(model, 1.0 + float(config.model_error))
    return model


def make_delay_diagram(config: DelayConfig, path=None) -> BuiltDiagram:
    """Build the delayed closed loop of Chapter 3 (module docstring).

    Args:
        config: the loop's parts and parameters (:class:`DelayConfig`).
        path: the desired path (``q``, ``sample``, ``start``, ``duration``; default
            :func:`armlab.diagrams.pick_place_path.default_path` for the arm).

    Returns:
        A :class:`~armlab.diagrams.built.BuiltDiagram` with systems ``plant``,
        ``controller``, ``desired``, and as configured ``predictor``, ``delay``,
        ``sensor``, ``s1_spring``; loggers ``state``, ``commanded_torque``,
        ``applied_torque``, ``prediction``; exported outputs ``state``,
        ``commanded_torque``, ``applied_torque`` (and ``predicted_state``); handles
        ``path``, ``q0``, ``holding_torque``, ``initial_input``, ``model``, ``chain``.
    """
    if not isinstance(config, DelayConfig):
        raise ArmlabInputError(f"make_delay_diagram takes a DelayConfig, got "
                               f"{type(config).__name__}")
    options, period = config.options, config.period
    chain = load_arm(config.arm, options)
    model = _controller_model(config)
    path = path or default_path(model)
    builder = DiagramBuilder()
    plant = builder.AddNamedSystem("plant", MultibodyPlant(config.plant_time_step))
    instance = add_arm(plant, config.arm, options, chain=chain)
    if config.payload_kg > 0:
        add_payload(plant, chain, float(config.payload_kg), instance)
    plant.Finalize()
    if not arm_indices(plant, chain).native_order:
        raise ArmlabInputError("the delay diagram takes one serial chain (not 'both')")
    n = chain.n
    spring = add_s1_springs(builder, plant, chain, options)

    q0 = np.array(path.start if config.q0 is None else config.q0, dtype=float)
    if q0.shape != (n,):
        raise ArmlabInputError(f"q0 must have {n} entries, got {q0.size}")
    hold = plant_holding_torque(plant, q0, chain, options)
    u_init = hold if config.initial_input == "hold" else np.zeros(n)

    gains = TrackingGains.of(DEFAULT_ALPHA if config.alpha is None else config.alpha,
                             DEFAULT_BETA if config.beta is None else config.beta, n=n)
    controller = builder.AddNamedSystem("controller", FeedbackLinearizingController(
        KappaLaw(model, gains), period, initial_torque=u_init))
    preview = config.preview
    if preview is None:
        preview = config.assumed if config.predictor != "none" else 0.0
    desired = builder.AddNamedSystem("desired", DesiredTrajectorySource(path, preview))
    builder.Connect(desired.get_output_port(), controller.GetInputPort("desired"))

    measured = plant.get_state_output_port()
    sensor = None
    if config.noise > 0:
        sensor = builder.AddNamedSystem("sensor", JointMeasurementNoise(
            n, float(config.noise), period, config.seed))
        builder.Connect(measured, sensor.get_input_port())
        measured = sensor.get_output_port()

    predictor = None
    acted_on = measured
    if config.predictor != "none":
        scheme = make_predictor(config.predictor, model, period, config.assumed_steps,
                                method=config.predictor_method,
                                substeps=config.predictor_substeps,
                                resync=config.predictor_resync,
                                backend=config.predictor_backend)
        x0 = np.concatenate([q0, np.zeros(n)])
        predictor = builder.AddNamedSystem("predictor", PredictorSystem(
            scheme, period, x0, u_init))
        builder.Connect(measured, predictor.GetInputPort("measured_state"))
        builder.Connect(controller.GetOutputPort("commanded_torque"),
                        predictor.GetInputPort("sent_torque"))
        acted_on = predictor.GetOutputPort("predicted_state")
    builder.Connect(acted_on, controller.GetInputPort("state"))

    N = config.steps
    line = None
    applied = controller.GetOutputPort("commanded_torque")
    if N > 0:
        line = builder.AddNamedSystem("delay", DiscreteTimeDelay(period, N - 1, n))
        builder.Connect(controller.GetOutputPort("commanded_torque"), line.get_input_port())
        applied = line.get_output_port()
    builder.Connect(applied, plant.get_actuation_input_port())

    loggers = {}
    for name, port in (("state", plant.get_state_output_port()),
                       ("commanded_torque", controller.GetOutputPort("commanded_torque")),
                       ("applied_torque", applied), ("prediction", acted_on)):
        log = LogVectorOutput(port, builder, period)
        log.set_name(f"{name}_log")
        loggers[name] = log
    builder.ExportOutput(plant.get_state_output_port(), "state")
    builder.ExportOutput(controller.GetOutputPort("commanded_torque"), "commanded_torque")
    builder.ExportOutput(applied, "applied_torque")
    if predictor is not None:
        builder.ExportOutput(predictor.GetOutputPort("predicted_state"), "predicted_state")
    diagram = builder.Build()
    diagram.set_name("delay_experiment")
    systems = {"plant": plant, "controller": controller, "desired": desired}
    for name, system in (("predictor", predictor), ("delay", line), ("sensor", sensor),
                         ("s1_spring", spring)):
        if system is not None:
            systems[name] = system
    built = BuiltDiagram(diagram, systems, loggers,
                         {"path": path, "q0": q0, "holding_torque": hold,
                          "initial_input": u_init, "model": model, "chain": chain,
                          "gains": gains},
                         set_initial=_set_initial)
    built.config = {
        "delay_s": float(config.delay), "delay_steps": N, "period_s": float(period),
        "assumed_delay_s": float(config.assumed), "assumed_delay_steps": config.assumed_steps,
        "predictor": config.predictor,
        "predictor_scheme": None if predictor is None else predictor.describe(),
        "preview_s": float(preview), "gains": gains.describe(),
        "model_error": float(config.model_error), "payload_kg": float(config.payload_kg),
        "noise_rad": float(config.noise), "seed": int(config.seed),
        "initial_input": config.initial_input, "plant_time_step_s": float(config.plant_time_step),
        "model_options": options.describe(), "arm": chain.describe(),
        "holding_torque_Nm": hold.tolist(), "initial_input_Nm": u_init.tolist(),
    }
    return built


def _set_initial(built: BuiltDiagram, ctx) -> None:
    """The arm at rest at q0, and the delay line full of the initial input (what was
    sent before t = 0)."""
    q0 = built.handles["q0"]
    plant = built.plant
    pctx = plant.GetMyMutableContextFromRoot(ctx)
    plant.SetPositions(pctx, q0)
    plant.SetVelocities(pctx, np.zeros(q0.size))
    line = built.systems.get("delay")
    if line is not None:
        lctx = line.GetMyMutableContextFromRoot(ctx)
        blocks = lctx.get_discrete_state_vector().size() // q0.size
        lctx.SetDiscreteState(np.tile(built.handles["initial_input"], blocks))
