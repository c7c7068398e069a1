"""What the delayed closed loop of Chapter 3 is made of: one frozen value, nested by
the loop's parts.

:class:`DelayConfig` is what :func:`armlab.diagrams.delay.make_delay_diagram` builds
and what ``armlab delay run`` parses its flags (or a scenario file) into. Its parts:

* ``timing`` (:class:`Timing`): the input delay D, the period Ts, the assumed delay D^,
  the sensor's output delay D_o, the desired preview;
* ``plant`` (:class:`~armlab.models.realistic_plant.PlantConfig`, the realistic plant
  shared with the energy-on-plant work): friction, URDF damping, saturation, payload,
  and the MultibodyPlant's time step;
* ``sensor`` (:class:`Sensor`): what the remote side reads (joint-angle noise, encoder
  resolution);
* ``robot`` (:class:`RobotSide`): the robot-side loop (all off: none);
* ``remote`` (a :data:`Remote`): the remote side, a tagged union of
  :class:`PredictorRemote` (kappa (3.72) on a prediction, with its correction) and
  :class:`ImpedanceRemote` (the path sent one delay ahead, no torque crossing);
* ``adaptive`` (:class:`Adaptation` or None): BaLSI on the remote model;
* ``start`` (:class:`Start`): the initial pose and what the line held before t = 0.

Every check runs in the parts' constructors and in :class:`DelayConfig`'s (the
checks across parts), before anything is built, and fails with one line naming the
bad value.

Designs are preset values of ``robot`` and ``remote`` (:data:`DESIGN_PARTS`):

* ``"seed"``: everything through the delay, the remote model with gravity, the seed's
  predictor; what ``armlab reproduce``'s seed rows run.
* ``"robust"``: the recommended combination (README, "Robust delay compensation"): at
  the robot side gravity compensation from the robot's own model, its momentum
  observer subtracting what that model does not explain, and per-joint damping on the
  inertia each joint feels; remotely the roll-out of that local loop from an
  extended-state observer's corrected state, minus its disturbance estimate.
* ``"impedance"``: the baseline a roboticist tries first: the known path sent one
  delay ahead, tracked by a local joint impedance; no torque crosses the delay.

The flat spelling of the same value (the flags of ``armlab delay run``, the sweep
parameters, :data:`FLAT`) is :meth:`DelayConfig.of`; a scenario file is
:func:`armlab.diagrams.delay_scenario.load_scenario`.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

from armlab.diagrams.delay_parts import (
    ADAPTIVE,
    CORRECTIONS,
    DEFAULT_PERIOD,
    DESIGNS,
    IDEAL_PLANT,
    INITIAL_INPUTS,
    INITIAL_RECORDS,
    PREDICTOR_BACKENDS,
    PREDICTOR_METHODS,
    PREDICTORS,
    Adaptation,
    Correction,
    ImpedanceRemote,
    PredictorRemote,
    Remote,
    Rollout,
    Sensor,
    Start,
    Timing,
    _choice,
    delay_steps,
)
from armlab.diagrams.delay_presets import (
    DESIGN_PARTS,
    FLAT,
    IMPEDANCE,
    ROBUST,
    SEED,
    SWITCHES,
    flat_view,
    parts_from_flat,
)
from armlab.diagrams.delay_robot_side import RobotSide
from armlab.errors import ArmlabInputError
from armlab.models.options import ModelOptions
from armlab.models.realistic_plant import PlantConfig

__all__ = ["ADAPTIVE", "CORRECTIONS", "DEFAULT_PERIOD", "DESIGNS", "DESIGN_PARTS", "FLAT",
           "IDEAL_PLANT", "IMPEDANCE", "INITIAL_INPUTS", "INITIAL_RECORDS",
           "PREDICTOR_BACKENDS", "PREDICTOR_METHODS", "PREDICTORS", "ROBUST", "SEED",
           "SWITCHES", "Adaptation", "Correction", "DelayConfig", "ImpedanceRemote",
           "PredictorRemote", "Remote", "RobotSide", "Rollout", "Sensor", "Start", "Timing",
           "delay_steps"]


@dataclass(frozen=True)
class DelayConfig:
    """The delayed loop X -> [predictor] -> kappa -> DiscreteTimeDelay -> plant, by parts
    (module docstring).

    Attributes:
        timing, plant, sensor, robot, remote, adaptive, start: the parts.
        arm, options: the arm (Baxter preset or any serial arm by ``options.urdf``).
        design: the name of the design whose presets ``robot`` and ``remote`` started
            from (a label for records; the parts are what is built).
    """

    timing: Timing
    plant: PlantConfig = IDEAL_PLANT
    sensor: Sensor = field(default_factory=Sensor)
    robot: RobotSide = field(default_factory=RobotSide)
    remote: Remote = field(default_factory=PredictorRemote)
    adaptive: Adaptation | None = None
    start: Start = field(default_factory=Start)
    arm: str = "right"
    options: ModelOptions = field(default_factory=ModelOptions)
    design: str = "seed"

    def __post_init__(self):
        _choice("design", self.design, DESIGNS)
        if self.plant.noise != 0.0:
            raise ArmlabInputError("the delay loop's measurement noise is its sensor's "
                                   f"(sensor.noise, rad), got plant velocity noise "
                                   f"{self.plant.noise!r}")
        t = self.timing
        impedance = self.remote.kind == "impedance"
        if t.steps == 0 and impedance:
            raise ArmlabInputError("the impedance baseline needs a delay of at least one "
                                   f"period, got {t.delay!r} s")
        if not impedance:
            self._check_predictor()
        self._check_adaptive()
        self._check_model_rotor()

    def _check_model_rotor(self) -> None:
        if self.robot.rotor_inertia == 0.0:
            return
        if not self.robot.looped or self.remote.kind == "impedance":
            raise ArmlabInputError("--model-rotor-inertia is the robot-side loop's model "
                                   "(and the remote's of the arm behind it): it needs a "
                                   "predictor design with local gravity or damping")
        if self.adaptive is not None:
            raise ArmlabInputError("--model-rotor-inertia does not run with --adaptive "
                                   "(the identifier's regressor has no rotor terms)")

    def _check_predictor(self) -> None:
        r, t = self.remote, self.timing
        scheme, kind = r.rollout.scheme, r.correction.kind
        if scheme != "none" and t.assumed_steps == 0:
            raise ArmlabInputError("a predictor needs an assumed delay of at least one "
                                   f"period, got {t.assumed!r} s")
        if kind != "seed" and scheme == "integral":
            raise ArmlabInputError(f"the {kind!r} correction rolls out; it does not "
                                   f"take predictor {scheme!r}")
        if kind != "seed" and scheme == "none":
            raise ArmlabInputError(f"the {kind!r} correction needs a predictor, got "
                                   f"predictor {scheme!r}")

    def _check_adaptive(self) -> None:
        if self.adaptive is None:
            return
        if self.remote.kind == "impedance":
            raise ArmlabInputError("the impedance baseline has no remote model to adapt")
        if self.remote.rollout.scheme == "integral":
            raise ArmlabInputError("adaptation runs with the roll-out predictor, got "
                                   f"predictor {self.remote.rollout.scheme!r}")

    @classmethod
    def of(cls, delay: float, predictor: str = "rollout", **flat) -> "DelayConfig":
        """The config of the flat spelling (:data:`FLAT`: the flags of ``armlab delay
        run`` and the sweep parameters): the ``design``'s preset parts (default
        ``"seed"``) with every given value in its place; a value left None keeps the
        preset's."""
        return cls(**parts_from_flat(dict(flat, delay=delay, predictor=predictor)))

    def with_(self, **flat) -> "DelayConfig":
        """A copy with some values changed, in the flat spelling (checked again)."""
        unknown = sorted(set(flat) - set(FLAT))
        if unknown:
            raise ArmlabInputError(f"unknown delay-loop setting {unknown[0]!r}")
        return DelayConfig.of(**{**self.flat(), **flat})

    def flat(self) -> dict:
        """The flat spelling of this config (:meth:`of` of it gives it back)."""
        return flat_view(self)

    def replace(self, **parts) -> "DelayConfig":
        """A copy with whole parts replaced (``timing=...``, ``robot=...``)."""
        return replace(self, **parts)

    # the readings every stage needs
    @property
    def delay(self) -> float:
        return self.timing.delay

    @property
    def period(self) -> float:
        return self.timing.period

    @property
    def assumed(self) -> float:
        return self.timing.assumed

    @property
    def preview(self) -> float:
        """How far ahead of t_k kappa's desired source looks, s: the timing part's
        preview, else D^ where a predictor runs and 0 where none does."""
        t = self.timing
        if t.preview is not None:
            return float(t.preview)
        return float(t.assumed) if self.remote.predicts else 0.0

    @property
    def predictor(self) -> str:
        """The predictor scheme kappa acts on (``"none"`` for the impedance baseline)."""
        return "none" if self.remote.kind == "impedance" else self.remote.rollout.scheme

    @property
    def seed(self) -> int:
        return self.sensor.seed

    def start_hold_s(self, seed_path: bool) -> float:
        """The start hold, s: the one asked for, or (``auto``) D^ on the generic path
        without adaptation, so that the motion begins when the first command can act,
        and 0 on the seed's path (Baxter's figures stay those of the seed's timing, the
        path moving from t = 0)."""
        if self.timing.start_hold is not None:
            return float(self.timing.start_hold)
        # adaptive: the identifier, as it stands, learns the arm poorly from a run that
        # begins at rest (lab6, D = 0.5 s: 20 % torque error against 0.5 % unheld), so
        # the adaptive loop keeps the path moving from t = 0 unless asked
        return 0.0 if seed_path or self.adaptive is not None else float(self.assumed)

    def local_reference_on(self, seed_path: bool) -> bool:
        """Whether the local loop holds the arm on the predicted state: ``on``, or
        ``auto`` anywhere but on the seed's path (Baxter's seed-path figures stay those
        of the design without it, bit for bit) and without adaptation (the identifier
        learns the arm from the remote torque as it arrives; the stiffness adds a
        torque it never sees)."""
        mode = self.robot.reference
        return mode == "on" or (mode == "auto" and not seed_path and self.adaptive is None)

    def path(self, dyn):
        """The default desired path of the loop on the arm of ``dyn`` (an
        :class:`~armlab.models.dynamics.ArmDynamics`): its
        :func:`~armlab.paths.pick_place.default_path`, holding the start pose
        for :meth:`start_hold_s` (D^ on the generic path, so the motion begins when the
        first command can act; none on the seed's path)."""
        from armlab.paths.pick_place import HeldPath, default_path, is_seed_path

        base = default_path(dyn)
        hold = self.start_hold_s(is_seed_path(dyn))
        return HeldPath(base, hold) if hold > 0 else base

    def plant_switches(self) -> dict:
        """The realism switches of the plant, JSON-ready (the ``plant`` key)."""
        p = self.plant
        out = {"damping": bool(p.damping), "friction": [p.viscous, p.coulomb],
               "saturate": bool(p.saturate), "quantize_rad": float(self.sensor.quantize),
               "payload_kg": float(p.payload_kg)}
        if p.rotor_inertia != 0.0:
            r = p.rotor_inertia
            out["rotor_inertia_kg_m2"] = list(r) if isinstance(r, tuple) else r
        return out

    def switches(self) -> dict:
        """The design's switches as built (the ``switches`` key)."""
        flat = self.flat()
        return {k: flat[k] for k in SWITCHES}

    def describe(self) -> dict:
        """The parts as plain JSON-ready data (what a scenario file holds)."""
        from armlab.diagrams.delay_scenario import config_to_dict

        return config_to_dict(self)
