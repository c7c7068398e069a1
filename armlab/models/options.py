"""Modelling switches shared by every model builder, in one place.

Defaults reproduce the seed's model (2.5): 7 links per arm, no joint friction or
damping, the S1 spring on, g = 9.81 m/s^2. Every choice is switchable.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path

from armlab.errors import ArmlabInputError
from armlab.models.spring import DEFAULT_S1_SPRING, S1SpringParams

#: Standard gravity used by default. The seed never states its value; 9.81 m/s^2 is
#: Drake's default and the textbook value of [93].
DEFAULT_GRAVITY = 9.81


@dataclass(frozen=True)
class ModelOptions:
    """What goes into an arm model (Baxter by default).

    Attributes:
        hand: include the hand link's mass (0.19125 kg, manufacturer's URDF). Default
            False: the seed's Tables 2.3-2.4 and its Lagrangian (2.2)-(2.3) sum over
            the 7 arm links only. The hand adds 0.9 % to the arm's mass.
        damping: include the manufacturer's joint damping (0.7 N m s/rad on every
            joint). Default False: (2.5) has no friction term and the seed attributes
            its model-vs-robot residuals to "unmodeled friction" (Sec. 2.2.2); the
            value is a Gazebo tuning number, and on the light wrist links its time
            constant I_eff / b is below 1 ms (see ``armlab model --json``,
            ``damping_time_constants_s``), ten times faster than Baxter's 10 ms
            control period, which makes an explicit integration of the plant stiff.
        spring: the S1 spring (2.3)-(2.4), or None for no spring.
        gravity: magnitude of gravitational acceleration in m/s^2, along -z of the
            robot's base frame.
        urdf: a URDF file (default: the shipped Baxter). A Baxter URDF with the
            manufacturer's joint names loads as the Baxter presets; any other file as
            the serial chain from ``base`` to ``tip`` (:mod:`armlab.models.arm`).
        base: the chain's base link, welded to the world (default: Baxter's
            ``base``, or the file's root link).
        tip: the chain's tip link (default: Baxter's ``<arm>_hand``, or the end of
            the file's only chain of moving joints).
    """

    hand: bool = False
    damping: bool = False
    spring: S1SpringParams | None = field(default_factory=lambda: DEFAULT_S1_SPRING)
    gravity: float = DEFAULT_GRAVITY
    urdf: str | Path | None = None
    base: str | None = None
    tip: str | None = None

    def __post_init__(self):
        if not isinstance(self.gravity, (int, float)) or not math.isfinite(self.gravity):
            raise ArmlabInputError(f"gravity must be a finite number, got {self.gravity!r}")
        if self.gravity < 0:
            raise ArmlabInputError(f"gravity must be >= 0 m/s^2, got {self.gravity!r}")
        if self.spring is not None and not isinstance(self.spring, S1SpringParams):
            raise ArmlabInputError(f"spring must be S1SpringParams or None, got {self.spring!r}")
        for name in ("base", "tip"):
            value = getattr(self, name)
            if value is not None and (not isinstance(value, str) or not value.strip()):
                raise ArmlabInputError(f"{name} must be a link name, got {value!r}")

    def with_(self, **changes) -> "ModelOptions":
        """A copy with some fields changed."""
        return replace(self, **changes)

    def describe(self) -> dict:
        """The options as plain JSON-ready data."""
        return {
            "hand": self.hand,
            "damping": self.damping,
            "spring": None if self.spring is None else self.spring.as_dict(),
            "gravity_m_s2": self.gravity,
            "urdf": None if self.urdf is None else str(self.urdf),
            "base": self.base,
            "tip": self.tip,
        }
