"""Global sensitivity of E over B_i and C_i (Sec. 2.4.3, Figs. 2.5-2.6): Sobol or
Morris indices by SALib, and the verdict on "B dominates C"."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from armlab.errors import ArmlabInputError
from armlab.experiments.energy_setup import EnergySetup
from armlab.experiments.result import Result
from armlab.io import atomic_savefig, write_result_json
from armlab.optimization.figures import plot_sensitivity
from armlab.optimization.sensitivity import (
    DEFAULT_C_RANGE,
    METHODS,
    problem,
    run_sensitivity,
)


@dataclass(frozen=True)
class SensitivityConfig:
    """Global sensitivity of E (2.13) to the S-curve parameters B_i and C_i of (2.9).

    Attributes:
        method: ``"sobol"`` or ``"morris"``.
        samples: base samples (Sobol, a power of 2; default 256) or trajectories
            (Morris, default 64).
        seed: random seed.
        c_range: (lo, hi) bounds of every exponent C_i, dimensionless (default 2.5,
            3.5: ours, the seed gives none); B_i ranges over (2.15)-(2.16).
        setup: arm, model and samples of (2.13).
    """

    method: str = "sobol"
    samples: int | None = None
    seed: int = 0
    c_range: tuple = DEFAULT_C_RANGE
    setup: EnergySetup = field(default_factory=EnergySetup)

    def __post_init__(self):
        if self.method not in METHODS:
            raise ArmlabInputError(f"unknown method {self.method!r}: choose sobol or morris")
        if len(self.c_range) != 2:
            raise ArmlabInputError(f"--c-range must be LO,HI, got {list(self.c_range)!r}")
        problem(tuple(self.c_range))


@dataclass
class SensitivityResult(Result):
    """Indices with confidence intervals and the verdict.

    Attributes:
        record: the JSON record: ``indices`` (Sobol S1/ST, dimensionless, or Morris
            mu*, J, each with its 95 % confidence interval), ``names``,
            ``B_dominates_C``.
    """

    record: dict

    @property
    def B_dominates_C(self) -> bool:
        """Whether the B_i indices sum to more than the C_i indices (Sec. 2.4.3's
        claim; ``record["B_dominates_C_every_joint"]`` asks it joint by joint)."""
        return self.record["B_dominates_C"]


    def write(self, out: str | Path) -> dict:
        """``sensitivity_<method>.json`` and ``sensitivity_<method>_indices.png`` into
        folder ``out``; returns the file names by role."""

        r, idx = self.record, self.record["indices"]
        if r["method"] == "sobol":
            fig = plot_sensitivity(r["names"], idx["S1"], idx["S1_conf"], idx["ST"],
                                   idx["ST_conf"], "Sobol indices of E (Figs. 2.5-2.6)")
        else:
            fig = plot_sensitivity(r["names"], idx["mu_star"], idx["mu_star_conf"],
                                   title="Morris mu* of E, J (Figs. 2.5-2.6)",
                                   labels=("mu*", ""))
        stem = f"sensitivity_{r['method']}"
        atomic_savefig(fig, Path(out) / f"{stem}_indices.png", dpi=100)
        files = {"indices": f"{stem}_indices.png", "json": f"{stem}.json"}
        r["files"] = files
        write_result_json(Path(out) / f"{stem}.json", r)
        return files


def run_energy_sensitivity(config: SensitivityConfig = SensitivityConfig(),
                           progress: Callable[[int], None] | None = None) -> SensitivityResult:
    """Sample (B, C), evaluate E of (2.13) (J) in compiled batches, analyse with SALib.

    Args:
        config: the method, samples and ranges.
        progress: optional callback with the evaluations done.
    """
    cost = config.setup.cost()
    r = run_sensitivity(cost, config.method, config.samples, config.seed,
                        tuple(config.c_range), progress)
    r["spring"] = cost.options.spring is not None
    r["model_options"] = cost.options.describe()
    return SensitivityResult(r)
