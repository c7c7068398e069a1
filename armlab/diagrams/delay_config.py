"""What the delayed closed loop of Chapter 3 is made of, as one checked, frozen value.

:class:`DelayConfig` is what :func:`armlab.diagrams.delay.make_delay_diagram` builds
and what ``armlab delay run`` parses its flags into; every check happens in its
constructor, before anything is built, and fails with one line naming the bad value.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

from armlab.errors import ArmlabInputError
from armlab.models.options import ModelOptions

#: Baxter's control period (100 Hz), s.
DEFAULT_PERIOD = 0.01
PREDICTORS = ("none", "rollout", "integral")
INITIAL_INPUTS = ("hold", "zero")
#: Numerical schemes of the predictors (armlab.controllers.predictor.METHODS).
PREDICTOR_METHODS = ("euler", "symplectic_euler", "heun", "midpoint", "rk4", "heun2")
PREDICTOR_BACKENDS = ("compiled", "python")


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
            ``"rollout"`` or ``"integral"`` (:mod:`armlab.controllers.predictor`).
        period: Ts, s.
        assumed_delay: the D^ the predictor (and the desired preview) assume;
            default D.
        alpha, beta: gains of (3.4) and (3.72), 1/s (default 5, 5).
        model_error: relative error of the controller's and predictor's link masses
            (0.1 for +10 %); the plant keeps the URDF's.
        payload_kg: a 3 cm sphere of this mass at the plant's end effector, unknown to
            every model.
        noise: std of joint-angle measurement noise, rad.
        seed: noise seed.
        initial_input: ``"hold"`` (the line holds the plant's holding torque before
            t = D) or ``"zero"``.
        arm, options: the arm (Baxter preset or any serial arm by ``options.urdf``).
        plant_time_step: 0 for a continuous plant (error-controlled integration), or
            the step of a discrete MultibodyPlant.
        predictor_method, predictor_substeps: the predictor's numerical scheme
            (default heun2 x 1 for the roll-out, rk4 x 1 for the integral).
        predictor_resync: re-anchor the integral predictor every so many steps (0:
            (3.8) as printed).
        predictor_backend: ``"compiled"`` or ``"python"`` (the reference).
        q0: initial configuration, rad (default: the path's start, at rest).
        preview: how far ahead the desired source looks, s (default: D^ with a
            predictor, 0 without).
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

    def __post_init__(self):
        if self.predictor not in PREDICTORS:
            raise ArmlabInputError(f"unknown predictor {self.predictor!r}; choose from "
                                   f"{', '.join(PREDICTORS)}")
        if self.initial_input not in INITIAL_INPUTS:
            raise ArmlabInputError(f"initial input must be one of "
                                   f"{', '.join(INITIAL_INPUTS)}, got {self.initial_input!r}")
        _finite("period", self.period, 0.0, lo_open=True, unit=" s")
        _finite("model error", self.model_error, -1.0, lo_open=True)
        _finite("payload", self.payload_kg, 0.0, unit=" kg")
        _finite("noise", self.noise, 0.0, unit=" rad")
        _finite("plant time step", self.plant_time_step, 0.0, unit=" s")
        if self.preview is not None:
            _finite("preview", self.preview, 0.0, unit=" s")
        n_hat = delay_steps("assumed delay", self.assumed, self.period)
        delay_steps("delay", self.delay, self.period)
        if self.predictor != "none" and n_hat == 0:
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

    def with_(self, **changes) -> "DelayConfig":
        """A copy with some fields changed (checked again)."""
        values = {k: getattr(self, k) for k in self.__dataclass_fields__}
        values.update(changes)
        return DelayConfig(**values)

    def describe(self) -> dict:
        d = asdict(self)
        d["options"] = self.options.describe()
        return d
