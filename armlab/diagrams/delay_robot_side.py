"""The robot side of the delayed closed loop, as parts of
:class:`~armlab.diagrams.delay_config.DelayConfig`: :class:`RobotSide` (the robot-side
loop: its model, gravity compensation, damping, momentum observer, local reference)
and :class:`RobotSensing` (how that loop senses the arm: encoders at the robot's
rate), each a frozen value that checks itself.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from armlab.diagrams.delay_settings import LOCAL_REFERENCES
from armlab.errors import ArmlabInputError
from armlab.models.realistic_plant import check_rotor_inertia
from armlab.validation import finite_float


@dataclass(frozen=True)
class RobotSensing:
    """The robot side senses as its firmware does (:mod:`armlab.controllers.robot_encoder`):
    encoders sampled at ``rate`` Hz, quantized to ``resolution`` rad, with reading noise
    of std ``noise`` rad (drawn from ``seed``), velocity by differencing through a
    low-pass at ``velocity_cutoff`` rad/s (None: ten times the local damping rate,
    :func:`~armlab.controllers.robot_encoder.velocity_cutoff`); ``observer_bound``: K_I
    bounded per joint by this noise
    (:func:`~armlab.controllers.robot_encoder.observer_gain_for_sensing`), or (False)
    the same on every joint."""

    rate: float = 1000.0
    resolution: float = 2.0 * math.pi / 2**14
    noise: float = 0.0
    seed: int = 0
    velocity_cutoff: float | None = None
    observer_bound: bool = True

    def __post_init__(self):
        finite_float("--robot-rate", self.rate, 0.0, lo_open=True, unit="Hz")
        if finite_float("--encoder-resolution", self.resolution, 0.0, unit="rad") == 0:
            raise ArmlabInputError("--encoder-resolution must be > 0 rad (an encoder "
                                   "resolves a finite angle), got 0")
        finite_float("--encoder-noise", self.noise, 0.0, unit="rad")
        if self.velocity_cutoff is not None:
            finite_float("velocity cutoff", self.velocity_cutoff, 0.0, lo_open=True, unit="rad/s")
        if not isinstance(self.observer_bound, bool):
            raise ArmlabInputError(f"--observer-bound must be on or off, got "
                                   f"{self.observer_bound!r}")


@dataclass(frozen=True)
class RobotSide:
    """The robot-side loop (all off: none).

    Attributes:
        model_error: the robot's own model's link-mass error.
        gravity: gravity compensation from the robot's model.
        damping: damping rate c, 1/s, per joint on the inertia it feels
            (b_i = c / (M_r^-1(q0))_ii).
        observer: K_I (1/s) of the robot's momentum observer whose residual the
            local loop subtracts (0: none; needs ``gravity``).
        reference: ``"on"``: the predicted state travels with the torque and the local
            loop holds the arm on it with the critically damped stiffness of its
            damping (:func:`~armlab.controllers.local_loop.critical_stiffness`);
            ``"off"``; ``"auto"`` (the robust design's): on, except on the seed's
            pick-and-place path and with adaptation
            (:meth:`~armlab.diagrams.delay_config.DelayConfig.local_reference_on`).
        sensing: how the robot side senses the arm (:class:`RobotSensing`), or None:
            it reads the plant's exact, continuous state.
        rotor_inertia: the actuators' reflected rotor inertia in the robot's model (and
            the remote's model of the arm behind the loop), kg m^2, as the plant's
            ``rotor_inertia`` is given (0: the URDF's links only); why: the docs' "Friction
            on the light wrist" (``docs/robot_conditions.md``).
    """

    model_error: float = 0.0
    gravity: bool = False
    damping: float = 0.0
    observer: float = 0.0
    reference: str = "off"
    sensing: RobotSensing | None = None
    rotor_inertia: float | tuple | str = 0.0

    def __post_init__(self):
        finite_float("robot model error", self.model_error, -1.0, lo_open=True)
        finite_float("local damping", self.damping, 0.0, unit="1/s")
        finite_float("local observer gain", self.observer, 0.0, unit="1/s")
        check_rotor_inertia(self.rotor_inertia, "--model-rotor-inertia")
        if self.observer and not self.gravity:
            raise ArmlabInputError("the robot's momentum observer works with local gravity "
                                   "compensation (--local-gravity)")
        if self.reference not in LOCAL_REFERENCES:
            raise ArmlabInputError(f"local reference must be one of "
                                   f"{', '.join(LOCAL_REFERENCES)}, got {self.reference!r}")

    @property
    def looped(self) -> bool:
        """Whether a robot-side loop stands between the line and the actuators."""
        return bool(self.gravity or self.damping > 0)
