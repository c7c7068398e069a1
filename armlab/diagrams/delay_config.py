"""What the delayed closed loop of Chapter 3 is made of, as one checked, frozen value.

:class:`DelayConfig` is what :func:`armlab.diagrams.delay.make_delay_diagram` builds
and what ``armlab delay run`` parses its flags into; every check happens in its
constructor, before anything is built, and fails with one line naming the bad value.

Designs (issue 11). A ``design`` is a preset of switches (:data:`PRESETS`); every
switch left None takes the design's value (:meth:`DelayConfig.resolved`), so
``design="robust"`` with ``local_observer=0.0`` is the robust design without the
robot's observer, and so on:

* ``"seed"``: everything through the delay, the remote model with gravity, the seed's
  predictor (:data:`SEED`); what ``armlab reproduce``'s seed rows run.
* ``"robust"``: the recommended combination (:data:`ROBUST`; README, "Robust delay
  compensation"): at the robot side gravity compensation from the robot's own model,
  its momentum observer subtracting what that model does not explain, and per-joint
  damping on the inertia each joint feels; remotely the roll-out of that local loop
  from an extended-state observer's corrected state, minus its disturbance estimate.
* ``"impedance"``: the baseline a roboticist tries first: the known path sent one
  delay ahead, tracked by a local joint impedance; no torque crosses the delay.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, replace

from armlab.errors import ArmlabInputError
from armlab.models.options import ModelOptions
from armlab.models.payload import MAX_MASS_KG

#: Baxter's control period (100 Hz), s.
DEFAULT_PERIOD = 0.01
PREDICTORS = ("none", "rollout", "integral")
INITIAL_INPUTS = ("hold", "zero")
#: Numerical schemes of the predictors (armlab.controllers.predictor.METHODS).
PREDICTOR_METHODS = ("euler", "symplectic_euler", "heun", "midpoint", "rk4", "heun2")
PREDICTOR_BACKENDS = ("compiled", "python")
DESIGNS = ("seed", "robust", "impedance")
CORRECTIONS = ("seed", "none", "observer", "integral")
INITIAL_RECORDS = ("line", "model")
ADAPTIVE = ("none", "balsi", "exact")
LOCAL_REFERENCES = ("auto", "on", "off")

#: The seed's design: everything through the delay, the seed's predictor.
SEED = dict(local_gravity=False, local_damping=0.0, local_observer=0.0, correction="seed",
            predictor_substeps=1, local_reference="off",
            alpha=5.0, beta=5.0, initial_record="line")
#: The recommended design (the box study, README): local gravity compensation from
#: the robot's model; the robot's momentum observer at K_I = 200 1/s subtracting what
#: that model does not explain (payload, its own gravity error, friction); per-joint
#: local damping at 20 1/s on the inertia each joint feels; remotely the roll-out of
#: that local loop corrected by the extended-state observer (state poles 15 1/s, a slow
#: disturbance pole 0.3 1/s: with the robot's observer in place the remote one mostly
#: filters the noise, and a fast disturbance channel costs robustness to D^), kappa
#: rates 3 1/s, 4 heun2 sub-steps a period (the damped wrist modes, up to 63 1/s, need
#: them for the exact-model error to stay at the delay-free one).
ROBUST = dict(local_gravity=True, local_damping=20.0, local_observer=200.0,
              correction="observer", alpha=3.0, beta=3.0, observer_rate=15.0,
              disturbance_rate=0.3, disturbance_order=1, predictor_substeps=4,
              initial_record="line", local_reference="auto")
#: The baseline: a joint impedance at rate 20 1/s (damping ratio 1), path feed-forward.
IMPEDANCE = dict(local_gravity=True, local_damping=0.0, local_observer=0.0,
                 correction="none", impedance_rate=20.0, initial_record="line",
                 local_reference="off")
PRESETS = {"seed": SEED, "robust": ROBUST, "impedance": IMPEDANCE}
#: Values of the switches no preset sets.
COMMON = dict(observer_rate=15.0, disturbance_rate=2.0, disturbance_order=1,
              integral_gain=0.5, impedance_rate=20.0, alpha=5.0, beta=5.0)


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


def _finite(name: str, value, lo=None, lo_open: bool = False, unit: str = ""):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or \
            not math.isfinite(value):
        raise ArmlabInputError(f"{name} must be a finite number{unit}, got {value!r}")
    if lo is not None and (value <= lo if lo_open else value < lo):
        raise ArmlabInputError(f"{name} must be {'>' if lo_open else '>='} {lo:g}{unit}, "
                               f"got {value!r}")
    return float(value)


@dataclass(frozen=True)
class DelayConfig:
    """The delayed loop X -> [predictor] -> kappa -> DiscreteTimeDelay -> plant.

    Attributes:
        delay: the true input delay D, s (a multiple of ``period``).
        predictor: ``"none"`` (kappa on the measured state, aimed at q_des(t)),
            ``"rollout"`` or ``"integral"`` (:mod:`armlab.controllers.predictor`); the
            seed design's scheme (the observer designs roll out).
        period: Ts, s.
        assumed_delay: the D^ the predictor (and the desired preview) assume;
            default D.
        alpha, beta: gains of (3.4) and (3.72), 1/s (default: the design's, 5 and 5
            for the seed).
        model_error: relative error of the remote model's link masses (0.1 for
            +10 %); the plant keeps the URDF's.
        payload_kg: a 3 cm sphere of this mass at the plant's end effector, unknown to
            every model.
        noise: std of joint-angle measurement noise, rad; seed: its seed.
        initial_input: ``"hold"`` (the line holds what held the plant at rest before
            t = D) or ``"zero"``.
        arm, options: the arm (Baxter preset or any serial arm by ``options.urdf``).
        plant_time_step: 0 for a continuous plant (error-controlled integration), or
            the step of a discrete MultibodyPlant.
        predictor_method, predictor_substeps: the roll-out's numerical scheme (default
            heun2 x 1 for the seed's roll-out, rk4 x 1 for the integral, heun2 x 4 for
            the robust design).
        predictor_resync: re-anchor the integral predictor every so many steps (0:
            (3.8) as printed).
        predictor_backend: ``"compiled"`` or ``"python"`` (the reference).
        q0: initial configuration, rad (default: the path's start, at rest).
        preview: how far ahead the desired source looks, s (default: D^ with a
            predictor, 0 without).
        design: one of :data:`DESIGNS`; the switches below left None take its preset.
        robot_model_error: the robot-side (local) model's link-mass error.
        friction: (viscous N m s/rad, Coulomb N m) on every joint of the plant.
        plant_damping: the URDF's joint damping in the plant (unknown to the remote).
        saturate: actuator torques clamped at the effort limits.
        quantize: encoder resolution, rad (0: none).
        output_delay: sensor delay D_o, s (the predictor spans D_o + D^).
        local_gravity: robot-side gravity compensation from the robot's model.
        local_damping: robot-side damping rate c, 1/s, per joint on the inertia it
            feels (b_i = c / (M_r^-1(q0))_ii).
        local_observer: K_I (1/s) of the robot's momentum observer whose residual the
            local loop subtracts (0: none).
        correction: ``"seed"`` (the seed's predictor) or ``"none"``, ``"observer"``,
            ``"integral"`` (:mod:`armlab.controllers.observer_predictor`).
        observer_rate, disturbance_rate, disturbance_order: the observer's poles, 1/s,
            and its disturbance model (1: constant, 2: ramp).
        integral_gain: k_i of ``"integral"``, 1/s^2.
        impedance_rate: the baseline's joint-impedance rate, 1/s.
        initial_record: what the controller believes was sent before t = 0:
            ``"line"`` (what the line holds; the robot reports it) or ``"model"`` (what
            holds its model at rest).
        adaptive: ``"none"``, ``"balsi"`` (the remote model is the BaLSI estimate,
            updated at its events) or ``"exact"`` (the base-parameter model at the
            plant's true values) (:mod:`armlab.diagrams.delay_adaptive`).
        adaptive_period: T of the identifier's trigger (4.8), s.
        local_reference: ``"on"``: the predicted state travels with the torque and the
            local loop holds the arm on it with the critically damped stiffness of its
            damping (:func:`~armlab.controllers.local_loop.critical_stiffness`);
            ``"off"``; ``"auto"`` (the robust design's): on, except on the seed's
            pick-and-place path and with ``adaptive`` (:meth:`local_reference_on`).
        start_hold: how long the default path holds its start pose before it moves,
            s (:class:`~armlab.diagrams.pick_place_path.HeldPath`); None (``auto``):
            D^ on the generic joint-space path of any arm but Baxter's right, none on
            the seed's pick-and-place path or with ``adaptive`` (:meth:`start_hold_s`).
    """

    delay: float
    predictor: str = "rollout"
    period: float = DEFAULT_PERIOD
    assumed_delay: float | None = None
    alpha: float | tuple | None = None
    beta: float | tuple | None = None
    model_error: float = 0.0
    payload_kg: float = 0.0
    noise: float = 0.0
    seed: int = 0
    initial_input: str = "hold"
    arm: str = "right"
    options: ModelOptions = field(default_factory=ModelOptions)
    plant_time_step: float = 0.0
    predictor_method: str | None = None
    predictor_substeps: int | None = None
    predictor_resync: int = 0
    predictor_backend: str = "compiled"
    q0: tuple | None = None
    preview: float | None = None
    design: str = "seed"
    robot_model_error: float = 0.0
    friction: tuple = (0.0, 0.0)
    plant_damping: bool = False
    saturate: bool = False
    quantize: float = 0.0
    output_delay: float = 0.0
    local_gravity: bool | None = None
    local_damping: float | None = None
    local_observer: float | None = None
    correction: str | None = None
    observer_rate: float | None = None
    disturbance_rate: float | None = None
    disturbance_order: int | None = None
    integral_gain: float | None = None
    impedance_rate: float | None = None
    initial_record: str | None = None
    adaptive: str = "none"
    adaptive_period: float = 0.25
    start_hold: float | None = None
    local_reference: str | None = None

    def __post_init__(self):
        if self.design not in DESIGNS:
            raise ArmlabInputError(f"unknown design {self.design!r}; choose from "
                                   f"{', '.join(DESIGNS)}")
        if self.predictor not in PREDICTORS:
            raise ArmlabInputError(f"unknown predictor {self.predictor!r}; choose from "
                                   f"{', '.join(PREDICTORS)}")
        if self.initial_input not in INITIAL_INPUTS:
            raise ArmlabInputError(f"initial input must be one of "
                                   f"{', '.join(INITIAL_INPUTS)}, got {self.initial_input!r}")
        _finite("period", self.period, 0.0, lo_open=True, unit=" s")
        _finite("model error", self.model_error, -1.0, lo_open=True)
        _finite("robot model error", self.robot_model_error, -1.0, lo_open=True)
        _finite("payload", self.payload_kg, 0.0, unit=" kg")
        if self.payload_kg > MAX_MASS_KG:
            raise ArmlabInputError(f"payload {self.payload_kg!r} kg is beyond the physical "
                                   f"range [0, {MAX_MASS_KG:g}] kg")
        _finite("noise", self.noise, 0.0, unit=" rad")
        _finite("encoder resolution", self.quantize, 0.0, unit=" rad")
        _finite("plant time step", self.plant_time_step, 0.0, unit=" s")
        fr = self.friction
        if not isinstance(fr, (tuple, list)) or len(fr) != 2:
            raise ArmlabInputError(f"friction must be (viscous, Coulomb), got {fr!r}")
        _finite("viscous friction", fr[0], 0.0, unit=" N m s/rad")
        _finite("Coulomb friction", fr[1], 0.0, unit=" N m")
        if self.preview is not None:
            _finite("preview", self.preview, 0.0, unit=" s")
        if self.start_hold is not None:
            _finite("--start-hold", self.start_hold, 0.0, unit=" s")
        # the delay first: a bad --delay also makes the default assumed delay bad
        n_true = delay_steps("delay", self.delay, self.period)
        n_hat = delay_steps("assumed delay", self.assumed, self.period)
        if n_true == 0 and self.design == "impedance":
            raise ArmlabInputError("the impedance baseline needs a delay of at least one "
                                   f"period, got {self.delay!r} s")
        delay_steps("output delay", self.output_delay, self.period)
        if self.predictor != "none" and n_hat == 0 and self.design != "impedance":
            raise ArmlabInputError("a predictor needs an assumed delay of at least one "
                                   f"period, got {self.assumed!r} s")
        if self.predictor_method is not None and \
                self.predictor_method not in PREDICTOR_METHODS:
            raise ArmlabInputError(f"unknown predictor method {self.predictor_method!r}; "
                                   f"choose from {', '.join(PREDICTOR_METHODS)}")
        if self.predictor_substeps is not None and (
                isinstance(self.predictor_substeps, bool) or self.predictor_substeps < 1):
            raise ArmlabInputError(f"--substeps must be >= 1, got {self.predictor_substeps!r}")
        if isinstance(self.predictor_resync, bool) or self.predictor_resync < 0:
            raise ArmlabInputError(f"resync must be an integer >= 0 steps, got "
                                   f"{self.predictor_resync!r}")
        if self.predictor_backend not in PREDICTOR_BACKENDS:
            raise ArmlabInputError(f"unknown predictor backend {self.predictor_backend!r}; "
                                   f"choose from {', '.join(PREDICTOR_BACKENDS)}")
        r = self.resolved() if any(getattr(self, k) is None for k in SWITCHES) else self
        if r.correction not in CORRECTIONS:
            raise ArmlabInputError(f"unknown correction {r.correction!r}; choose from "
                                   f"{', '.join(CORRECTIONS)}")
        if r.initial_record not in INITIAL_RECORDS:
            raise ArmlabInputError(f"initial record must be line or model, got "
                                   f"{r.initial_record!r}")
        _finite("local damping", r.local_damping, 0.0, unit=" 1/s")
        _finite("local observer gain", r.local_observer, 0.0, unit=" 1/s")
        for name in ("observer_rate", "disturbance_rate", "integral_gain", "impedance_rate"):
            _finite(name.replace("_", " "), getattr(r, name), 0.0, lo_open=True)
        if r.disturbance_order not in (1, 2):
            raise ArmlabInputError(f"disturbance model order must be 1 or 2, got "
                                   f"{r.disturbance_order!r}")
        if r.local_observer and not r.local_gravity:
            raise ArmlabInputError("the robot's momentum observer works with local gravity "
                                   "compensation (--local-gravity)")
        if r.correction != "seed" and self.predictor == "integral":
            raise ArmlabInputError(f"the {r.correction!r} correction rolls out; it does not "
                                   f"take predictor {self.predictor!r}")
        if r.correction != "seed" and self.predictor == "none" and r.design != "impedance":
            raise ArmlabInputError(f"the {r.correction!r} correction needs a predictor, got "
                                   f"predictor {self.predictor!r}")
        if r.local_reference not in LOCAL_REFERENCES:
            raise ArmlabInputError(f"local reference must be one of "
                                   f"{', '.join(LOCAL_REFERENCES)}, got {r.local_reference!r}")
        self._check_adaptive(r)

    def _check_adaptive(self, r) -> None:
        if self.adaptive not in ADAPTIVE:
            raise ArmlabInputError(f"unknown adaptation {self.adaptive!r}; choose from "
                                   f"{', '.join(ADAPTIVE)}")
        _finite("adaptive period", self.adaptive_period, 0.0, lo_open=True, unit=" s")
        if self.adaptive == "none":
            return
        if r.design == "impedance":
            raise ArmlabInputError("the impedance baseline has no remote model to adapt")
        if self.predictor == "integral":
            raise ArmlabInputError("adaptation runs with the roll-out predictor, got "
                                   f"predictor {self.predictor!r}")

    def resolved(self) -> "DelayConfig":
        """This config with every None switch filled from its design's preset."""
        preset = dict(COMMON)
        preset.update(PRESETS[self.design])
        changes = {k: v for k, v in preset.items() if getattr(self, k) is None}
        return replace(self, **changes) if changes else self

    def start_hold_s(self, seed_path: bool) -> float:
        """The start hold, s: the one asked for, or (``auto``) D^ on the generic path
        without an adaptive remote model,
        so that the motion begins when the first command can act, and 0 on the seed's
        path (Baxter's figures stay those of the seed's timing, the path moving from
        t = 0)."""
        if self.start_hold is not None:
            return float(self.start_hold)
        # adaptive: the identifier, as it stands, learns the arm poorly from a run that
        # begins at rest (lab6, D = 0.5 s: 20 % torque error against 0.5 % unheld), so
        # the adaptive loop keeps the path moving from t = 0 unless asked
        return 0.0 if seed_path or self.adaptive != "none" else float(self.assumed)

    def local_reference_on(self, seed_path: bool) -> bool:
        """Whether the local loop holds the arm on the predicted state: ``on``, or
        ``auto`` anywhere but on the seed's path (Baxter's seed-path figures stay those
        of the design without it, bit for bit). Needs the local damping (the stiffness
        is its critically damped partner) and a remote predictor."""
        mode = self.resolved().local_reference
        # adaptive: the identifier learns the arm from the remote torque as it arrives
        # (the arm the local loop presents); the stiffness adds a torque it never sees
        return mode == "on" or (mode == "auto" and not seed_path and self.adaptive == "none")

    @property
    def assumed(self) -> float:
        """D^, s."""
        return self.delay if self.assumed_delay is None else self.assumed_delay

    @property
    def steps(self) -> int:
        """N = D / Ts."""
        return delay_steps("delay", self.delay, self.period)

    @property
    def assumed_steps(self) -> int:
        return delay_steps("assumed delay", self.assumed, self.period)

    @property
    def output_steps(self) -> int:
        """N_o = D_o / Ts."""
        return delay_steps("output delay", self.output_delay, self.period)

    def with_(self, **changes) -> "DelayConfig":
        """A copy with some fields changed (checked again)."""
        return replace(self, **changes)

    def plant_switches(self) -> dict:
        """The realism switches of the plant, JSON-ready (the ``plant`` key)."""
        return {"damping": bool(self.plant_damping), "friction": list(self.friction),
                "saturate": bool(self.saturate), "quantize_rad": float(self.quantize),
                "payload_kg": float(self.payload_kg)}

    def describe(self) -> dict:
        d = asdict(self)
        d["options"] = self.options.describe()
        d["friction"] = list(self.friction)
        return d


#: The switches a design's preset fills (fields left None).
SWITCHES = ("local_gravity", "local_damping", "local_observer", "correction", "alpha",
            "beta", "observer_rate", "disturbance_rate", "disturbance_order",
            "integral_gain", "impedance_rate", "initial_record", "local_reference")


def delay_path(config: DelayConfig, dyn):
    """The default desired path of the delayed loop on the arm of ``dyn`` (an
    :class:`~armlab.models.dynamics.ArmDynamics`): its
    :func:`~armlab.diagrams.pick_place_path.default_path`, holding the start pose for
    the config's start hold (:meth:`DelayConfig.start_hold_s`: D^ on the generic path,
    so the motion begins when the first command can act; none on the seed's path)."""
    from armlab.diagrams.pick_place_path import HeldPath, default_path, is_seed_path

    path = default_path(dyn)
    hold = config.start_hold_s(is_seed_path(dyn))
    return HeldPath(path, hold) if hold > 0 else path
