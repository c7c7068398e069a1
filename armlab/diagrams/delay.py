"""The input-delay experiment of Chapter 3 as one Drake diagram.

    path --(preview D^)--> desired --+
                                     v
    plant.state -> [noise] -> controller kappa (+ predictor), every Ts, ZOH
                                     | commanded_torque
                                     v
                           DiscreteTimeDelay (Ts, N - 1 updates)  = delay D = N Ts
                                     | applied_torque
                                     v
    MultibodyPlant (Baxter arm, + payload) <- S1 spring (applied_generalized_force)

Timing. The controller updates at t_k = k Ts and holds tau_k on [t_k, t_{k+1}). A
``DiscreteTimeDelay`` updating at the same instants samples the controller's output
*before* the controller's own update (Drake evaluates all discrete updates of one
instant on the same pre-update context), i.e. it receives tau_{k-1} at t_k; with
``delay_time_steps = N - 1`` it hands tau_k to the plant on [t_{k+N}, t_{k+N+1}), a delay
of exactly D = N Ts. D = 0 connects the controller straight to the plant. A delay
that is not a whole number of periods is rejected (:func:`delay_steps`): the
controller is sampled, so the only delays it can meet are multiples of Ts.

Input history. What the delay line holds for t < D is a choice the seed leaves
implicit; its robot "remains stationary" until t = D, i.e. it was holding itself
before the run. The default, ``initial_input="hold"``, fills the line (and the
predictor's record of sent torques, and the controller's held output) with the
holding torque G(q(0)) of the *plant* at rest at q(0), so the arm stays put until the
first computed torque arrives. ``"zero"`` fills it with zeros: the arm falls under
gravity for D seconds.

Loggers (named ``state_log``, ``commanded_torque_log``, ``applied_torque_log``,
``prediction_log``) sample every Ts. Drake publishes a periodic log at t_k before the
discrete updates of t_k, so a held signal logged at t_k is the value held over
[t_{k-1}, t_k); :func:`collect` re-times them to the start of their hold interval.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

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
from armlab.controllers.predictor import PREDICTORS, make_predictor
from armlab.errors import ArmlabInputError
from armlab.models.arm import load_arm
from armlab.models.plant import add_arm, add_s1_springs, arm_indices
from armlab.models.dynamics import ArmDynamics
from armlab.models.options import ModelOptions
from armlab.models.perturb import scale_link_masses

#: Baxter's control period (100 Hz), s.
DEFAULT_PERIOD = 0.01
INITIAL_INPUTS = ("hold", "zero")


def delay_steps(name: str, delay, period: float) -> int:
    """``delay`` as a whole number of periods, or a one-line error naming it."""
    if isinstance(delay, bool) or not isinstance(delay, (int, float)) or not math.isfinite(delay):
        raise ArmlabInputError(f"{name} must be a finite number of seconds, got {delay!r}")
    if delay < 0:
        raise ArmlabInputError(f"{name} must be >= 0 s, got {delay!r}")
    steps = round(delay / period)
    if abs(steps * period - delay) > 1e-9 * max(1.0, delay):
        raise ArmlabInputError(
            f"{name} = {delay!r} s is not a multiple of the control period {period!r} s "
            f"(the sampled controller can only meet whole periods; try "
            f"{steps * period:.10g} s)")
    return int(steps)


class JointMeasurementNoise(LeafSystem):
    """Measured [q; qd] = true + noise, drawn per control period (seeded).

    Joint angles get independent Gaussian noise n_k of std ``sigma`` rad, redrawn at
    each sample t_k and held. Baxter's joint velocities are differences of angle
    readings, so the velocity reading carries (n_k - n_{k-1}) / Ts on top of the true
    velocity (std sqrt(2) sigma / Ts). n_k comes from NumPy's generator seeded with
    (seed, k): the same seed gives the same bytes, whatever the simulation steps.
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


@dataclass
class DelayExperiment:
    """What :func:`make_delay_diagram` built, with handles to its parts."""

    diagram: object
    plant: MultibodyPlant
    controller: FeedbackLinearizingController
    delay_line: object | None
    loggers: dict
    path: object
    q0: np.ndarray
    holding_torque: np.ndarray
    initial_input: np.ndarray
    config: dict = field(default_factory=dict)

    def initial_context(self):
        """The diagram's context at t = 0: the arm at rest at q0, and the delay line
        full of the initial input (what was sent before t = 0)."""
        ctx = self.diagram.CreateDefaultContext()
        pctx = self.plant.GetMyMutableContextFromRoot(ctx)
        self.plant.SetPositions(pctx, self.q0)
        self.plant.SetVelocities(pctx, np.zeros(self.q0.size))
        if self.delay_line is not None:
            lctx = self.delay_line.GetMyMutableContextFromRoot(ctx)
            blocks = lctx.get_discrete_state_vector().size() // self.q0.size
            lctx.SetDiscreteState(np.tile(self.initial_input, blocks))
        return ctx


#: Radius of the payload sphere, m (a small object held at the gripper endpoint).
PAYLOAD_RADIUS = 0.03


def add_payload(plant: MultibodyPlant, arm: str, mass: float, instance) -> None:
    """A solid sphere centred on the gripper endpoint, unknown to every model."""
    body = plant.AddRigidBody(f"{arm}_payload", instance,
                              SpatialInertia.SolidSphereWithMass(mass, PAYLOAD_RADIUS))
    plant.WeldFrames(plant.GetFrameByName(f"{arm}_gripper"), body.body_frame())


def plant_holding_torque(plant, q0, options: ModelOptions, arm: str) -> np.ndarray:
    """Actuator torque that holds the plant (links, payload, S1 spring) at rest at q0."""
    from armlab.models.spring import spring_gravity_term

    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, q0)
    g = -plant.CalcGravityGeneralizedForces(ctx)  # tau_g is the force; G = -tau_g
    if options.spring is not None:
        idx = arm_indices(plant, load_arm(arm, options))
        s1 = idx.joint_names.index(f"{arm}_s1")
        g[idx.velocity_indices[s1]] += spring_gravity_term(q0[idx.position_indices[s1]],
                                                           options.spring)
    return g


def make_delay_diagram(delay: float, predictor: str = "none", *, path=None,
                       period: float = DEFAULT_PERIOD, assumed_delay: float | None = None,
                       alpha=None, beta=None, model_error: float = 0.0,
                       payload_kg: float = 0.0, noise: float = 0.0, seed: int = 0,
                       initial_input: str = "hold", arm: str = "right",
                       options: ModelOptions | None = None, plant_time_step: float = 0.0,
                       predictor_method: str | None = None,
                       predictor_substeps: int | None = None,
                       predictor_resync: int = 0, predictor_backend: str = "compiled",
                       q0=None, preview: float | None = None) -> DelayExperiment:
    """Build the delayed closed loop of Chapter 3.

    Args:
        delay: the true input delay D, s (a multiple of ``period``).
        predictor: ``"none"`` (kappa on the measured state, aimed at q_des(t)),
            ``"rollout"`` or ``"integral"`` (:mod:`armlab.controllers.predictor`).
        path: the desired path (default :class:`PickPlacePath`).
        period: Ts, s.
        assumed_delay: the D^ the predictor (and the desired preview) assume; default D.
        alpha, beta: gains of (3.72) (default :mod:`feedback_linearization` defaults).
        model_error: relative error of the controller's and predictor's link masses
            (e.g. 0.1 for +10 %); the plant keeps the URDF's.
        payload_kg: a 3 cm sphere of this mass at the plant's gripper, unknown to every model.
        noise: std of joint-angle measurement noise, rad (:class:`JointMeasurementNoise`).
        seed: noise seed.
        initial_input: ``"hold"`` or ``"zero"`` (module docstring).
        options: model switches shared by plant and controller model.
        plant_time_step: 0 for a continuous plant (error-controlled integration, the
            default), > 0 for a discrete MultibodyPlant.
        predictor_method, predictor_substeps: numerical scheme of the predictor.
        predictor_resync: re-anchor the integral predictor every so many steps (0: (3.8)
            as printed; :class:`armlab.controllers.predictor.IntegralPredictor`).
        predictor_backend: ``"compiled"`` (default) or ``"python"`` (the reference
            implementation; :mod:`armlab.controllers.predictor`).
        q0: initial configuration (default: the path's start, at rest).
        preview: how far ahead the desired source looks (default: D^ with a
            predictor, 0 without).
    """
    from armlab.diagrams.pick_place_path import PickPlacePath

    options = options or ModelOptions()
    if predictor not in PREDICTORS:
        raise ArmlabInputError(f"unknown predictor {predictor!r}; choose from "
                               f"{', '.join(PREDICTORS)}")
    if initial_input not in INITIAL_INPUTS:
        raise ArmlabInputError(f"initial input must be one of {', '.join(INITIAL_INPUTS)}, "
                               f"got {initial_input!r}")
    if not isinstance(model_error, (int, float)) or not math.isfinite(model_error) \
            or model_error <= -1.0:
        raise ArmlabInputError(f"model error must be a finite fraction > -1 (-100 %), got "
                               f"{model_error!r}")
    if not isinstance(payload_kg, (int, float)) or not math.isfinite(payload_kg) \
            or payload_kg < 0:
        raise ArmlabInputError(f"payload must be a finite mass >= 0 kg, got {payload_kg!r}")
    if not isinstance(noise, (int, float)) or not math.isfinite(noise) or noise < 0:
        raise ArmlabInputError(f"noise must be a finite number >= 0 rad, got {noise!r}")
    N = delay_steps("delay", delay, period)
    D_hat = delay if assumed_delay is None else assumed_delay
    N_hat = delay_steps("assumed delay", D_hat, period)
    if predictor != "none" and N_hat == 0:
        raise ArmlabInputError("a predictor needs an assumed delay of at least one period, "
                               f"got {D_hat!r} s")
    path = path or PickPlacePath()

    builder = DiagramBuilder()
    plant = builder.AddNamedSystem("plant", MultibodyPlant(plant_time_step))
    chain = load_arm(arm, options)
    instance = add_arm(plant, arm, options, chain=chain)
    if payload_kg > 0:
        add_payload(plant, arm, float(payload_kg), instance)
    plant.Finalize()
    idx = arm_indices(plant, chain)
    n = len(idx.joint_names)
    ident = np.arange(n)
    if not (np.array_equal(idx.position_indices, ident) and np.array_equal(
            idx.velocity_indices, ident) and np.array_equal(idx.actuator_indices, ident)):
        raise ArmlabInputError("the delay diagram expects one arm in joint order S0...W2")
    add_s1_springs(builder, plant, chain, options)

    q0 = np.array(path.start if q0 is None else q0, dtype=float)
    hold = plant_holding_torque(plant, q0, options, arm)
    u_init = hold if initial_input == "hold" else np.zeros(n)

    model = ArmDynamics(arm, options)
    if model_error != 0.0:
        model = scale_link_masses(model, 1.0 + float(model_error))
    gains = TrackingGains.of(DEFAULT_ALPHA if alpha is None else alpha,
                             DEFAULT_BETA if beta is None else beta)
    law = KappaLaw(model, gains)
    scheme = make_predictor(predictor, model, period, max(N_hat, 1), method=predictor_method,
                            substeps=predictor_substeps, resync=predictor_resync,
                            backend=predictor_backend)
    x0 = np.concatenate([q0, np.zeros(n)])
    controller = builder.AddNamedSystem("controller", FeedbackLinearizingController(
        law, period, initial_torque=u_init, predictor=scheme, initial_state=x0))
    if preview is None:
        preview = D_hat if scheme is not None else 0.0
    desired = builder.AddNamedSystem("desired", DesiredTrajectorySource(path, preview))
    builder.Connect(desired.get_output_port(), controller.GetInputPort("desired"))

    if noise > 0:
        sensor = builder.AddNamedSystem("joint_sensor",
                                        JointMeasurementNoise(n, float(noise), period, seed))
        builder.Connect(plant.get_state_output_port(), sensor.get_input_port())
        builder.Connect(sensor.get_output_port(), controller.GetInputPort("state"))
    else:
        builder.Connect(plant.get_state_output_port(), controller.GetInputPort("state"))

    if N == 0:
        line = None
        applied = controller.GetOutputPort("commanded_torque")
    else:
        line = builder.AddNamedSystem("delay_line", DiscreteTimeDelay(period, N - 1, n))
        builder.Connect(controller.GetOutputPort("commanded_torque"), line.get_input_port())
        applied = line.get_output_port()
    builder.Connect(applied, plant.get_actuation_input_port())

    loggers = {}
    for name, port in (("state", plant.get_state_output_port()),
                       ("commanded_torque", controller.GetOutputPort("commanded_torque")),
                       ("applied_torque", applied),
                       ("prediction", controller.GetOutputPort("prediction"))):
        log = LogVectorOutput(port, builder, period)
        log.set_name(f"{name}_log")
        loggers[name] = log
    diagram = builder.Build()
    diagram.set_name("delay_experiment")
    exp = DelayExperiment(diagram, plant, controller, line, loggers, path, q0, hold, u_init)
    exp.config = {
        "delay_s": float(delay), "delay_steps": N, "period_s": float(period),
        "assumed_delay_s": float(D_hat), "assumed_delay_steps": N_hat,
        "predictor": predictor,
        "predictor_scheme": None if scheme is None else scheme.describe(),
        "preview_s": float(preview), "gains": gains.describe(),
        "model_error": float(model_error), "payload_kg": float(payload_kg),
        "noise_rad": float(noise), "seed": int(seed), "initial_input": initial_input,
        "plant_time_step_s": float(plant_time_step), "model_options": options.describe(),
        "holding_torque_Nm": hold.tolist(), "initial_input_Nm": u_init.tolist(),
    }
    return exp


# -- running it ----------------------------------------------------------------------

#: Error-controlled integration of the continuous plant (see README: chosen by the
#: accuracy/speed study in ``armlab delay study``).
DEFAULT_INTEGRATOR = "runge_kutta5"
DEFAULT_ACCURACY = 1e-6
#: Drake schemes without an error estimate (fixed step = ``max_step``).
FIXED_STEP_INTEGRATORS = ("runge_kutta2", "explicit_euler", "semi_explicit_euler")
#: Divergence bounds (the watches of :func:`delay_watches`).
ERROR_BOUND_RAD = 1.0
JOINT_RANGE_MARGIN_RAD = 0.5
VELOCITY_BOUND_RAD_S = 20.0


def delay_watches(exp: DelayExperiment, error_bound: float = ERROR_BOUND_RAD):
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
    from armlab.diagrams.simulate import Watch, watch_port

    plant, path = exp.plant, exp.path
    lower, upper = plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits()
    n = exp.q0.size
    port = plant.get_state_output_port()
    cache = {"t": None}

    def state(root):
        # the monitor asks every watch at the end of each step: read the state once
        t = root.get_time()
        if cache["t"] != t:
            cache["x"] = port.Eval(plant.GetMyContextFromRoot(root))
            cache["t"] = t
        return cache["x"]

    def outside(root):
        q = state(root)[:n]
        return np.maximum(np.maximum(lower - q, q - upper), 0.0)

    def speed(root):
        return state(root)[n:]

    def error(root):
        return path.q(root.get_time()) - state(root)[:n]

    return [
        Watch("plant state", state),
        watch_port("commanded torque", exp.controller,
                   exp.controller.GetOutputPort("commanded_torque")),
        Watch("joint excursion beyond its range (rad)", outside, JOINT_RANGE_MARGIN_RAD),
        Watch("joint speed (rad/s)", speed, VELOCITY_BOUND_RAD_S),
        Watch("tracking error (rad)", error, error_bound),
    ]


@dataclass
class DelayRun:
    """Logs of one run, re-timed; ``outcome`` from run_simulation."""

    outcome: object
    t: np.ndarray            # state sample times t_k
    x: np.ndarray            # (K, 14) plant state at t_k
    q_des: np.ndarray        # (K, 7) desired path at t_k
    t_hold: np.ndarray       # start of each hold interval of the torques below
    commanded: np.ndarray    # tau_j computed at t_hold[j]
    applied: np.ndarray      # torque applied on [t_hold[j], t_hold[j] + Ts)
    prediction: np.ndarray   # state the law acted on at t_hold[j] (P or X)
    wall_s: float


def collect(exp: DelayExperiment, simulator) -> tuple:
    """(t, x, t_hold, commanded, applied, prediction) from the loggers (module doc)."""
    ctx = simulator.get_context()
    logs = {k: v.FindLog(ctx) for k, v in exp.loggers.items()}
    t = logs["state"].sample_times()
    x = logs["state"].data().T
    period = exp.config["period_s"]
    # held signals: the sample logged at t_k is the value held on [t_{k-1}, t_k)
    tl = logs["commanded_torque"].sample_times()
    keep = tl > 0.5 * period
    t_hold = tl[keep] - period
    return (t, x, t_hold, logs["commanded_torque"].data().T[keep],
            logs["applied_torque"].data().T[keep], logs["prediction"].data().T[keep])


def simulate_experiment(exp: DelayExperiment, duration: float, *,
                        integrator: str = DEFAULT_INTEGRATOR,
                        accuracy: float = DEFAULT_ACCURACY, max_step: float | None = None,
                        watches=None, context=None) -> DelayRun:
    """Run ``exp`` for ``duration`` s through the shared divergence mechanism.

    A continuous plant is integrated by ``integrator`` (a Drake scheme name) with at
    most ``max_step`` (default Ts) per step and, when the scheme estimates its error,
    the target ``accuracy``; a discrete plant steps at its own time step.
    """
    from pydrake.systems.analysis import ResetIntegratorFromFlags, Simulator

    from armlab.diagrams.simulate import run_simulation

    context = context or exp.initial_context()
    simulator = Simulator(exp.diagram, context)
    if exp.config["plant_time_step_s"] == 0.0:
        ResetIntegratorFromFlags(simulator, integrator, max_step or exp.config["period_s"])
        if integrator not in FIXED_STEP_INTEGRATORS:
            simulator.get_mutable_integrator().set_target_accuracy(accuracy)
    watches = delay_watches(exp) if watches is None else watches
    outcome, simulator = run_simulation(exp.diagram, duration, watches, simulator=simulator)
    t, x, t_hold, cmd, app, pred = collect(exp, simulator)
    q_des = exp.path.sample_many(t)[0] if t.size else np.zeros((0, exp.q0.size))
    return DelayRun(outcome, t, x, q_des, t_hold, cmd, app, pred, outcome.wall_s)
