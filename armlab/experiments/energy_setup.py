"""What every energy experiment shares: the arm model and the sampling of (2.13)."""

from __future__ import annotations

from dataclasses import dataclass, field

from armlab.errors import ArmlabInputError
from armlab.models.arm import load_arm
from armlab.models.options import ModelOptions
from armlab.optimization.energy import EnergyCost
from armlab.optimization.trajectory import DEFAULT_DT, DEFAULT_N
from armlab.validation import positive_float, positive_int


@dataclass(frozen=True)
class EnergySetup:
    """The map B -> E(B) of (2.20): which arm, which model switches, which samples.

    Attributes:
        arm: ``"right"`` or ``"left"``.
        options: model switches (default: the seed's 7 links, S1 spring on).
        N: samples k = 0 ... N-1 (default 800).
        dt: sample time, s (default 0.01; t_f = N dt = 8 s).

    Raises:
        ArmlabInputError: N or dt is not positive.
    """

    arm: str = "right"
    options: ModelOptions = field(default_factory=ModelOptions)
    N: int = DEFAULT_N
    dt: float = DEFAULT_DT

    def __post_init__(self):
        positive_int("N", self.N)
        positive_float("dt", self.dt)

    def cost(self) -> EnergyCost:
        """The compiled energy cost (2.13)/(2.20) of this setup, in J.

        Raises:
            ArmlabInputError: the arm is not a Baxter (the S-curve of Tables 2.5-2.6 is
                defined for its 7 joints).
        """
        chain = load_arm(self.arm, self.options)
        if not chain.is_baxter:
            raise ArmlabInputError(
                f"the energy experiments use the seed's S-curve of Tables 2.5-2.6, defined "
                f"for Baxter's 7 joints; {chain.label!r} ({chain.source}) is another arm")
        return EnergyCost(self.options, N=self.N, dt=self.dt, arm=self.arm)
