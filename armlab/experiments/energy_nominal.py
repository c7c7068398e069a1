"""The energy (2.13)/(2.20) of one S-curve motion (2.9): per joint, peaks, limits."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from armlab.experiments.energy_setup import EnergySetup
from armlab.experiments.result import Result
from armlab.io import atomic_savefig, atomic_write_json
from armlab.optimization.energy import EnergyReport
from armlab.optimization.figures import plot_torques
from armlab.optimization.trajectory import check_B

#: The seed's nominal energy (Sec. 2.5), printed beside ours.
SEED_NOMINAL_J = 45.34


@dataclass(frozen=True)
class NominalConfig:
    """The nominal S-curve motion (2.9) whose energy (2.13) is evaluated.

    Attributes:
        setup: arm, model and samples.
        B: rates B_i of (2.9), in 1/s^C_i (default: Table 2.6's); must lie within the
            bounds (2.15)-(2.16).
    """

    setup: EnergySetup = field(default_factory=EnergySetup)
    B: tuple | None = None


@dataclass
class NominalResult(Result):
    """The motion's energy and its breakdown, with the sampled torques.

    Attributes:
        energy_J: E of (2.13), J.
        report: the sampled torques (N m) and velocities
            (:class:`armlab.optimization.energy.EnergyReport`).
        record: the JSON record (per-joint energy in J, peaks, limit violations, B,
            switches, the seed's 45.34 J).
    """

    energy_J: float
    report: EnergyReport
    record: dict


    def write(self, out: str | Path) -> dict:
        """``nominal.json`` and ``torques.png`` into folder ``out``; returns the names."""

        out = Path(out)
        atomic_savefig(plot_torques({"nominal": self.report}), out / "torques.png", dpi=110)
        atomic_write_json(out / "nominal.json", self.record)
        self.record["files"] = {"json": "nominal.json", "torques": "torques.png"}
        return self.record["files"]


def run_nominal(config: NominalConfig = NominalConfig()) -> NominalResult:
    """E(B) of (2.13) (J) with its per-joint split, damping energy, peaks and limit
    violations.

    Raises:
        ArmlabInputError: B outside (2.15)-(2.16), or an arm that is not a Baxter.
    """
    B = None if config.B is None else check_B(config.B, "--B")
    cost = config.setup.cost()
    rep = cost.report(B)
    o = cost.options
    record = rep.as_dict()
    record.update({
        "B": (cost.trajectory.B if B is None else np.asarray(B, dtype=float)).tolist(),
        "spring": o.spring is not None, "hand": o.hand, "damping": o.damping,
        "gravity_mps2": o.gravity, "dt_s": cost.dt, "N": cost.N, "t_f_s": cost.N * cost.dt,
        "arm": cost.arm, "seed_energy_J": SEED_NOMINAL_J,
    })
    return NominalResult(rep.energy_J, rep, record)
