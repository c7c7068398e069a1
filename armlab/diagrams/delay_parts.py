"""The parts of the delayed closed loop (:class:`~armlab.diagrams.delay_config.DelayConfig`),
each a frozen value that checks itself: timing (and the network), the remote side's
sensor, the remote side (a tagged union of the predictor designs and the impedance
baseline), the adaptation and the start. The robot side's parts are in
:mod:`armlab.diagrams.delay_robot_side`; the plant part is the realistic plant shared
with the energy-on-plant work (:class:`~armlab.models.realistic_plant.PlantConfig`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from armlab.errors import ArmlabInputError
from armlab.validation import finite_float
from armlab.diagrams.delay_settings import (  # noqa: F401 (the parts' choices)
    ADAPTIVE,
    CORRECTIONS,
    DESIGNS,
    INITIAL_INPUTS,
    INITIAL_RECORDS,
    LOCAL_REFERENCES,
    PREDICTOR_BACKENDS,
    PREDICTOR_METHODS,
    PREDICTORS,
    PLANS,
    UNDERRUNS,
)
from armlab.models.network import Link
from armlab.models.realistic_plant import PlantConfig

#: Baxter's control period (100 Hz), s.
DEFAULT_PERIOD = 0.01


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


def _choice(what: str, value, choices) -> None:
    if value not in choices:
        raise ArmlabInputError(f"unknown {what} {value!r}; choose from {', '.join(choices)}")


@dataclass(frozen=True)
class Network:
    """The packet network between the two sides, both directions
    (:mod:`armlab.controllers.network_schedule`): with it the input delay D is the
    robot's playout delay (each command acts at its stamped time), and D_o the
    remote's.

    Attributes:
        up, down: the command and measurement directions
            (:class:`armlab.models.network.Link`).
        clock_offset: the robot clock's true offset from the remote's, s.
        estimate: the remote estimates the offset from timestamped echoes (NTP); False:
            it knows it.
        sync: how long the echoes run before the motion starts, s.
        plan: slots each command packet covers (1: its own; more: the next ones too).
        plan_along: what a packet plans for the later slots it covers: ``"path"`` its
            command with kappa's feed-forward advanced along the desired path (the
            feedback part held), or ``"hold"`` the command itself
            (:mod:`armlab.controllers.network_schedule`).
        underrun: what the robot does when no packet covers a slot: ``"hold"`` its
            last command, or ``"ramp"`` it down with time constant ``ramp_s``.
        tick: the robot's clock tick, s (its loop rate's period).
        seed: the network's seed (packets drawn from it and their indices only).
        horizon: how long the tabulated network lasts, s (a longer run is refused).
    """

    up: Link = field(default_factory=Link)
    down: Link = field(default_factory=Link)
    clock_offset: float = 0.0
    estimate: bool = True
    sync: float = 1.0
    plan: int = 1
    plan_along: str = "path"
    underrun: str = "hold"
    ramp_s: float = 0.1
    tick: float = 0.001
    seed: int = 0
    horizon: float = 120.0

    def __post_init__(self):
        for name in ("up", "down"):
            if not isinstance(getattr(self, name), Link):
                raise ArmlabInputError(f"network.{name} must be a Link, got "
                                       f"{getattr(self, name)!r}")
        finite_float("clock offset", self.clock_offset, unit="s")
        finite_float("sync time", self.sync, 0.0, unit="s")
        if isinstance(self.plan, bool) or not isinstance(self.plan, int) or self.plan < 1:
            raise ArmlabInputError(f"--plan must be an integer >= 1, got {self.plan!r}")
        _choice("plan", self.plan_along, PLANS)
        _choice("underrun behaviour", self.underrun, UNDERRUNS)
        finite_float("ramp time constant", self.ramp_s, 0.0, lo_open=True, unit="s")
        finite_float("robot clock tick", self.tick, 0.0, lo_open=True, unit="s")
        finite_float("network horizon", self.horizon, 0.0, lo_open=True, unit="s")


@dataclass(frozen=True)
class Timing:
    """When things happen.

    Attributes:
        delay: the true input delay D, s (a multiple of ``period``).
        period: Ts, s.
        assumed_delay: the D^ the predictor (and the desired preview) assume; None: D.
        output_delay: the sensor's delay D_o, s (the predictor spans D_o + D^).
        preview: how far ahead the desired source looks, s (None: D^ with a
            predictor, 0 without).
        network: the packet network that carries the delays (:class:`Network`), or
            None: fixed delay lines.
        start_hold: how long the default path holds its start pose before it moves,
            s (:class:`~armlab.paths.pick_place.HeldPath`); None (``auto``):
            D^ on the generic joint-space path of any arm but Baxter's right, none on
            the seed's pick-and-place path or with adaptation
            (:meth:`~armlab.diagrams.delay_config.DelayConfig.start_hold_s`).
    """

    delay: float
    period: float = DEFAULT_PERIOD
    assumed_delay: float | None = None
    output_delay: float = 0.0
    preview: float | None = None
    network: Network | None = None
    start_hold: float | None = None

    def __post_init__(self):
        finite_float("period", self.period, 0.0, lo_open=True, unit="s")
        if self.start_hold is not None:
            finite_float("--start-hold", self.start_hold, 0.0, unit="s")
        if self.preview is not None:
            finite_float("preview", self.preview, 0.0, unit="s")
        # the delay first: a bad --delay also makes the default assumed delay bad.
        # The counts are derived once, here, and every stage reads them (not a field:
        # a derived value, outside equality, the scenario file and replace()).
        object.__setattr__(self, "_steps", (
            delay_steps("delay", self.delay, self.period),
            delay_steps("assumed delay", self.assumed, self.period),
            delay_steps("output delay", self.output_delay, self.period)))
        if self.network is not None:
            self._check_network()

    def _check_network(self) -> None:
        from armlab.controllers.network_schedule import check_playout

        net = self.network
        check_playout(net.up, self.delay, self.period)
        ratio = self.period / net.tick
        if abs(ratio - round(ratio)) > 1e-9:
            raise ArmlabInputError(f"the robot clock tick {net.tick!r} s must divide the "
                                   f"control period {self.period!r} s")
        if self.output_delay > 0 and self.output_delay < net.down.latency:
            raise ArmlabInputError(f"output delay {self.output_delay!r} s is shorter than "
                                   f"the network's minimum delay {net.down.latency!r} s")
        delay_steps("sync time", net.sync, self.period)

    @property
    def assumed(self) -> float:
        """D^, s."""
        return self.delay if self.assumed_delay is None else self.assumed_delay

    @property
    def steps(self) -> int:
        """N = D / Ts."""
        return self._steps[0]

    @property
    def assumed_steps(self) -> int:
        """N^ = D^ / Ts."""
        return self._steps[1]

    @property
    def output_steps(self) -> int:
        """N_o = D_o / Ts."""
        return self._steps[2]


@dataclass(frozen=True)
class Sensor:
    """What the remote side measures: the joint angles, read through an encoder of
    ``quantize`` rad resolution (0: exact) with white noise of std ``noise`` rad,
    drawn from ``seed``."""

    noise: float = 0.0
    quantize: float = 0.0
    seed: int = 0

    def __post_init__(self):
        finite_float("noise", self.noise, 0.0, unit="rad")
        finite_float("encoder resolution", self.quantize, 0.0, unit="rad")


@dataclass(frozen=True)
class Rollout:
    """The predictor: ``scheme`` ``"none"``, ``"rollout"`` or ``"integral"``
    (:mod:`armlab.controllers.predictor`), its numerical ``method`` and ``substeps``
    (None: the scheme's defaults, heun2 x 1 for the roll-out, rk4 x 1 for the
    integral), ``resync`` (re-anchor the integral every so many steps; 0: (3.8) as
    printed) and ``backend`` (``"compiled"`` or ``"python"``, the reference)."""

    scheme: str = "rollout"
    method: str | None = None
    substeps: int | None = None
    resync: int = 0
    backend: str = "compiled"

    def __post_init__(self):
        _choice("predictor", self.scheme, PREDICTORS)
        if self.method is not None:
            _choice("predictor method", self.method, PREDICTOR_METHODS)
        if self.substeps is not None and (isinstance(self.substeps, bool) or self.substeps < 1):
            raise ArmlabInputError(f"--substeps must be >= 1, got {self.substeps!r}")
        if isinstance(self.resync, bool) or self.resync < 0:
            raise ArmlabInputError(f"resync must be an integer >= 0 steps, got "
                                   f"{self.resync!r}")
        _choice("predictor backend", self.backend, PREDICTOR_BACKENDS)


@dataclass(frozen=True)
class Correction:
    """How the prediction corrects itself (:mod:`armlab.controllers.observer_predictor`):
    ``kind`` ``"seed"`` (the seed's predictor), ``"none"``, ``"observer"`` or
    ``"integral"``; the observer's poles ``observer_rate``, ``disturbance_rate`` (1/s)
    and disturbance model ``disturbance_order`` (1: constant, 2: ramp); k_i of
    ``"integral"``, ``integral_gain`` 1/s^2."""

    kind: str = "seed"
    observer_rate: float = 15.0
    disturbance_rate: float = 2.0
    disturbance_order: int = 1
    integral_gain: float = 0.5

    def __post_init__(self):
        _choice("correction", self.kind, CORRECTIONS)
        for name in ("observer_rate", "disturbance_rate", "integral_gain"):
            finite_float(name.replace("_", " "), getattr(self, name), 0.0, lo_open=True)
        if self.disturbance_order not in (1, 2):
            raise ArmlabInputError(f"disturbance model order must be 1 or 2, got "
                                   f"{self.disturbance_order!r}")


@dataclass(frozen=True)
class PredictorRemote:
    """The remote side of the predictor designs: kappa (3.72) with gains ``alpha``,
    ``beta`` (1/s; one value or one per joint) on the prediction of ``rollout``
    corrected by ``correction``, on a model whose link masses are off by
    ``model_error``; ``initial_record``: what it believes was sent before t = 0,
    ``"line"`` (what the line holds; the robot reports it) or ``"model"`` (what holds
    its model at rest)."""

    kind = "predictor"
    model_error: float = 0.0
    alpha: float | tuple = 5.0
    beta: float | tuple = 5.0
    rollout: Rollout = field(default_factory=Rollout)
    correction: Correction = field(default_factory=Correction)
    initial_record: str = "line"

    def __post_init__(self):
        finite_float("model error", self.model_error, -1.0, lo_open=True)
        if self.initial_record not in INITIAL_RECORDS:
            raise ArmlabInputError(f"initial record must be line or model, got "
                                   f"{self.initial_record!r}")

    @property
    def predicts(self) -> bool:
        """Whether a predictor block runs (any correction, or the seed's with a scheme)."""
        return self.correction.kind != "seed" or self.rollout.scheme != "none"


@dataclass(frozen=True)
class ImpedanceRemote:
    """The baseline's remote side: the known path sent one assumed delay ahead, tracked
    at the robot by a joint impedance of ``rate`` 1/s (damping ratio 1) on the robot
    model's inertia; the remote model's ``model_error`` is unused (no model there)."""

    kind = "impedance"
    rate: float = 20.0
    model_error: float = 0.0

    def __post_init__(self):
        finite_float("impedance rate", self.rate, 0.0, lo_open=True)
        finite_float("model error", self.model_error, -1.0, lo_open=True)


#: The remote side: one of these (``remote.kind`` tells which).
Remote = PredictorRemote | ImpedanceRemote


@dataclass(frozen=True)
class Adaptation:
    """The remote model adapted: ``kind`` ``"balsi"`` (the BaLSI estimate, updated at
    its events) or ``"exact"`` (the base-parameter model at the plant's true values)
    (:mod:`armlab.diagrams.delay_adaptive`); ``period``: T of the trigger (4.8), s."""

    kind: str = "balsi"
    period: float = 0.25

    def __post_init__(self):
        _choice("adaptation", self.kind, ADAPTIVE[1:])
        finite_float("adaptive period", self.period, 0.0, lo_open=True, unit="s")


@dataclass(frozen=True)
class Start:
    """The run's start: pose ``q0`` (rad; None: the path's start), at rest, and what
    the line held before t = 0: ``"hold"`` (what held the plant at rest) or
    ``"zero"``."""

    q0: tuple | None = None
    input: str = "hold"

    def __post_init__(self):
        if self.input not in INITIAL_INPUTS:
            raise ArmlabInputError(f"initial input must be one of "
                                   f"{', '.join(INITIAL_INPUTS)}, got {self.input!r}")


#: The delay loop's ideal plant (the seed's): the URDF arm, nothing else.
IDEAL_PLANT = PlantConfig(damping=False, saturate=False)
