"""What :func:`armlab.diagrams.robust_delay.make_robust_delay_diagram` builds from.

:class:`RobustDelayConfig` (frozen, JSON-ready) names every switch of issue 11; a
``design`` is a preset of them (:data:`PRESETS`): every field left None takes the
design's value (:meth:`RobustDelayConfig.resolved`), so ``design="robust"`` with
``local_observer=0.0`` is the robust design without the robot's observer, and so on.
:func:`check_config` rejects bad values with one line each.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, replace

from armlab.controllers.local_loop import check_model_error
from armlab.controllers.robust_predictor import CORRECTIONS
from armlab.diagrams.delay import DEFAULT_PERIOD
from armlab.errors import ArmlabInputError

DESIGNS = ("seed", "robust", "impedance")

#: The switches of each design (fields of RobustDelayConfig left None).
SEED = dict(local_gravity=False, local_damping=0.0, correction="seed", alpha=5.0, beta=5.0,
            initial_record="line")
#: The recommended design (issue 11 note; the box study): local gravity compensation
#: from the robot's model; the robot's momentum observer at K_I = 200 1/s subtracting
#: what that model does not explain (payload, its own gravity error, friction); diagonal
#: local damping at 20 1/s on the inertia each joint feels; remotely, the roll-out of
#: that local loop corrected by the extended-state observer (state poles 15 1/s, a
#: slow disturbance pole 0.3 1/s: with the robot's observer in place the remote one
#: mostly filters the noise, and a fast disturbance channel costs D^-robustness),
#: kappa rates 3 1/s (K_p = 9 s^-2, K_d = 6 s^-1), 4 heun2
#: sub-steps a period (the damped wrist modes, up to 63 1/s, need them for the
#: exact-model error to stay at the delay-free one).
ROBUST = dict(local_gravity=True, local_damping=20.0, local_damping_shape="diagonal",
              local_observer=200.0, correction="observer", alpha=3.0, beta=3.0,
              observer_rate=15.0, disturbance_rate=0.3, disturbance_order=1, substeps=4,
              initial_record="line")
#: Baseline joint impedance: rate w (1/s), damping ratio 1, path feed-forward.
IMPEDANCE = dict(local_gravity=True, local_damping=0.0, correction="none",
                 impedance_rate=20.0, initial_record="line")
PRESETS = {"seed": SEED, "robust": ROBUST, "impedance": IMPEDANCE}


@dataclass(frozen=True)
class RobustDelayConfig:
    """Everything :func:`make_robust_delay_diagram` builds from (JSON-ready).

    Attributes:
        delay: true input delay D, s (a multiple of ``period``).
        design: one of :data:`DESIGNS`; None fields below take the design's preset.
        model_error: remote model's link-mass error (0.1 = +10 %).
        robot_model_error: the robot-side (local) model's link-mass error.
        payload_kg: a sphere at the gripper, unknown to every model.
        assumed_delay: the D^ the remote side assumes (default D).
        noise: joint-angle noise std, rad; seed: its seed.
        friction: (viscous N m s/rad, Coulomb N m) on every joint of the plant.
        damping: the URDF's joint damping (0.7 N m s/rad) in the plant.
        saturate: clamp actuator torques at the effort limits.
        quantize: encoder resolution, rad (0: none).
        output_delay: sensor delay D_o, s (the predictor spans D_o + D^).
        local_gravity: robot-side gravity compensation from the robot's model.
        local_damping: robot-side damping rate c, 1/s.
        local_damping_shape: ``"inertia"`` (-c M_r(q) qd, every direction at rate c)
            or ``"diagonal"`` (b_i = c / (M_r^-1(q0))_ii per joint).
        local_observer: K_I (1/s) of the robot's momentum observer whose residual the
            local loop subtracts (0: none; :mod:`armlab.controllers.local_observer`).
        correction: ``"seed"`` (the seed's predictor and controller) or one of
            :data:`armlab.controllers.robust_predictor.CORRECTIONS`.
        alpha, beta: kappa's rates (3.72), 1/s.
        observer_rate: observer poles, 1/s; disturbance_rate: its disturbance pole
            (default observer_rate); disturbance_order: 1 (constant) or 2 (ramp);
        gravity_regressor: the observer's d^ fitted by a gravity regressor and
            evaluated along the path (:mod:`armlab.controllers.gravity_regressor`);
            integral_gain: for ``"integral"``.
        impedance_rate: the baseline's joint-impedance rate, 1/s.
        initial_input: ``"hold"`` or ``"zero"``; initial_record: ``"line"``/``"model"``.
        method, substeps: the roll-out's integration scheme.
        period: Ts, s.
    """

    delay: float = 1.0
    design: str = "robust"
    model_error: float = 0.0
    robot_model_error: float = 0.0
    payload_kg: float = 0.0
    assumed_delay: float | None = None
    noise: float = 0.0
    seed: int = 0
    friction: tuple = (0.0, 0.0)
    damping: bool = False
    saturate: bool = False
    quantize: float = 0.0
    output_delay: float = 0.0
    local_gravity: bool | None = None
    local_damping: float | None = None
    local_damping_shape: str | None = None
    local_observer: float | None = None
    correction: str | None = None
    alpha: float | None = None
    beta: float | None = None
    observer_rate: float | None = None
    disturbance_rate: float | None = None
    disturbance_order: int | None = None
    gravity_regressor: bool | None = None
    integral_gain: float | None = None
    impedance_rate: float | None = None
    initial_input: str = "hold"
    initial_record: str | None = None
    method: str = "heun2"
    substeps: int | None = None
    period: float = DEFAULT_PERIOD
    extra: dict = field(default_factory=dict, compare=False)

    def resolved(self) -> "RobustDelayConfig":
        """This config with every None switch filled from its design's preset."""
        if self.design not in DESIGNS:
            raise ArmlabInputError(f"unknown design {self.design!r}; choose from "
                                   f"{', '.join(DESIGNS)}")
        preset = dict(PRESETS[self.design])
        preset.setdefault("observer_rate", 15.0)
        preset.setdefault("disturbance_rate", 2.0)
        preset.setdefault("disturbance_order", 1)
        preset.setdefault("gravity_regressor", False)
        preset.setdefault("local_observer", 0.0)
        preset.setdefault("substeps", 1)
        preset.setdefault("local_damping_shape", "diagonal")
        preset.setdefault("integral_gain", 0.5)
        preset.setdefault("impedance_rate", 20.0)
        preset.setdefault("alpha", 5.0)
        preset.setdefault("beta", 5.0)
        changes = {k: v for k, v in preset.items() if getattr(self, k) is None}
        return replace(self, **changes)

    def describe(self) -> dict:
        d = asdict(self)
        d.pop("extra")
        d["friction"] = list(self.friction)
        return d


def check_config(cfg: RobustDelayConfig) -> None:
    """One clear ArmlabInputError for the first bad value of a resolved config."""
    check_model_error("model error", cfg.model_error)
    check_model_error("robot model error", cfg.robot_model_error)
    for name, v in (("payload", cfg.payload_kg), ("noise", cfg.noise),
                    ("encoder resolution", cfg.quantize)):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
            raise ArmlabInputError(f"{name} must be a finite number >= 0, got {v!r}")
    fr = cfg.friction
    if not isinstance(fr, (tuple, list)) or len(fr) != 2 or any(
            isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v)
            or v < 0 for v in fr):
        raise ArmlabInputError(f"friction must be (viscous, Coulomb), two finite numbers "
                               f">= 0, got {fr!r}")
    if cfg.correction not in CORRECTIONS + ("seed",):
        raise ArmlabInputError(f"unknown correction {cfg.correction!r}; choose from "
                               f"seed, {', '.join(CORRECTIONS)}")
    if cfg.initial_input not in ("hold", "zero"):
        raise ArmlabInputError(f"initial input must be hold or zero, got {cfg.initial_input!r}")
    if cfg.local_damping_shape not in ("inertia", "diagonal"):
        raise ArmlabInputError(f"local damping shape must be inertia or diagonal, got "
                               f"{cfg.local_damping_shape!r}")
    if isinstance(cfg.local_damping, bool) or not isinstance(cfg.local_damping, (int, float)) \
            or not math.isfinite(cfg.local_damping) or cfg.local_damping < 0:
        raise ArmlabInputError(f"local damping must be a finite rate >= 0 1/s, got "
                               f"{cfg.local_damping!r}")
    if cfg.initial_record not in ("line", "model"):
        raise ArmlabInputError(f"initial record must be line or model, got "
                               f"{cfg.initial_record!r}")
