"""BaLSI on the 7-DOF Baxter (the seed's future work, Ch. 4): an unknown payload at
the gripper and link-mass errors, identified from the URDF's base regressor while the
arm tracks the pick-and-place path or the energy-optimal S-curve; compared with no
adaptation, Slotine-Li and the exact model."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from armlab.diagrams.balsi_arm import IDENTIFIERS, check_identifier, run_arm_case
from armlab.diagrams.balsi_arm_cases import CASES, make_arm_case
from armlab.errors import ArmlabInputError
from armlab.io import atomic_save_npz, finite_or_none, write_result_json


@dataclass(frozen=True)
class BalsiArmConfig:
    """Attributes:
        case: ``"pick-place"`` or ``"energy-optimal"``.
        identifiers: a subset of ``"balsi"``, ``"none"``, ``"slotine-li"``,
            ``"exact"``.
        payload_kg: the unknown payload's mass (default the case's, 1 kg).
        payload_com: its centre of mass in the gripper frame, m (3 values).
        model_error: relative error of the model's link masses (default +30 %).
        B: the energy-optimal rates (default: SNOPT on the model, in-process).
    """

    case: str = "pick-place"
    identifiers: tuple = ("balsi",)
    payload_kg: float | None = None
    payload_com: tuple | None = None
    model_error: float | None = None
    B: tuple | None = None

    def __post_init__(self):
        if self.case not in CASES:
            raise ArmlabInputError(f"unknown case {self.case!r} for the 7-DOF arm; choose "
                                   f"from {', '.join(CASES)}")
        if not self.identifiers:
            raise ArmlabInputError("no identifier selected")
        for ident in self.identifiers:
            check_identifier(ident)
        self.arm_case()

    def arm_case(self):
        return make_arm_case(self.case, payload_kg=self.payload_kg,
                             payload_com=self.payload_com, model_error=self.model_error,
                             B=None if self.B is None else tuple(self.B))


@dataclass
class BalsiArmResult:
    """One run per identifier (summary with ``base_parameters``,
    ``torque_prediction_rms_Nm``, ``torque_rms_Nm``, trigger times, tracking)."""

    case: object
    runs: dict

    def to_json(self) -> dict:
        def one(run):
            s = dict(run.summary)
            s.pop("events", None)
            return finite_or_none(s)

        if len(self.runs) == 1:
            return one(next(iter(self.runs.values())))
        return {"case": self.case.name, "arm": "baxter", "identifier": "all",
                "runs": {k: one(r) for k, r in self.runs.items()}}

    def write(self, out: str | Path) -> list[str]:
        """``balsi_baxter_<case>_<identifier>.json`` and ``.npz`` per run."""
        out = Path(out)
        files = []
        for ident, run in self.runs.items():
            stem = f"balsi_baxter_{self.case.name}_{ident}"
            atomic_save_npz(out / f"{stem}.npz", t=run.t, state=run.state,
                            desired=run.desired, torque=run.torque,
                            theta_hat=run.theta_hat)
            s = finite_or_none(dict(run.summary))
            s["events"] = [ev.as_dict() for ev in run.events]
            write_result_json(out / f"{stem}.json", s)
            files += [f"{stem}.npz", f"{stem}.json"]
        return files


def run_balsi_arm(config: BalsiArmConfig = BalsiArmConfig()) -> BalsiArmResult:
    """Simulate the case once per identifier."""
    case = config.arm_case()
    return BalsiArmResult(case, {ident: run_arm_case(case, ident)
                                 for ident in config.identifiers})


__all__ = ["BalsiArmConfig", "BalsiArmResult", "IDENTIFIERS", "run_balsi_arm"]
