"""BaLSI on the 7-DOF Baxter (the seed's future work, Ch. 4): an unknown payload at
the gripper and link-mass errors, identified from the URDF's base regressor while the
arm tracks the pick-and-place path or the energy-optimal S-curve; compared with no
adaptation, Slotine-Li and the exact model."""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator, SimulatorConfig

from armlab.diagrams.balsi_arm import (
    ERROR_BOUND,
    IDENTIFIERS,
    RATE_BOUND,
    TORQUE_BOUND,
    arm_model,
    check_identifier,
    make_arm_balsi_diagram,
)
from armlab.diagrams.balsi_arm_cases import ArmBalsiCase
from armlab.diagrams.built import BuiltDiagram
from armlab.simulation.simulate import Watch, run_simulation
from armlab.scoring.balsi_arm import summarize
from armlab.diagrams.balsi_arm_cases import CASES, make_arm_case
from armlab.diagrams.balsi_scale import arm_scale
from armlab.errors import ArmlabInputError
from armlab.experiments.balsi_run import BalsiRun
from armlab.io import atomic_save_npz, finite_or_none, write_result_json
from armlab.models.options import ModelOptions


def make_simulator(built: BuiltDiagram, case: ArmBalsiCase) -> Simulator:
    simulator = Simulator(built.diagram, built.initial_context())
    ApplySimulatorConfig(SimulatorConfig(integration_scheme=case.integrator,
                                         accuracy=case.accuracy, max_step_size=case.period,
                                         use_error_control=True,
                                         publish_every_time_step=False), simulator)
    return simulator


def _watches(built: BuiltDiagram):
    plant, path = built.plant, built.handles.path
    torque = built.diagram.GetOutputPort("torque")
    port = plant.get_state_output_port()

    def state(root):
        return port.Eval(plant.GetMyContextFromRoot(root))

    n = built.handles.dynamics.n
    return [Watch("joint rate (rad/s)", lambda r: state(r)[n:], RATE_BOUND),
            Watch("torque (N m)", lambda r: torque.Eval(r), TORQUE_BOUND),
            Watch("tracking error (rad)", lambda r: state(r)[:n] - path.q(r.get_time()),
                  ERROR_BOUND)]


def run_arm_case(case: ArmBalsiCase, identifier: str = "balsi",
                 options: ModelOptions | None = None) -> BalsiRun:
    """Simulate ``case`` with ``identifier``; summary plus logs."""
    start = time.perf_counter()
    built = make_arm_balsi_diagram(case, identifier, options)
    simulator = make_simulator(built, case)
    build_s = time.perf_counter() - start
    path = built.handles.path
    outcome, simulator = run_simulation(built.diagram, case.run_duration(path),
                                        _watches(built), simulator=simulator)
    root = simulator.get_context()
    logs = {k: built.log(k, root) for k in built.loggers}
    t = logs["state"].sample_times()
    state, desired = logs["state"].data().T, logs["desired"].data().T
    torque, theta_hat = logs["torque"].data().T, logs["theta_hat"].data().T
    events = ()
    if "identifier" in built.systems:
        ident = built["identifier"]
        events = ident.events(ident.GetMyContextFromRoot(root))
    theta_final = np.asarray(built.diagram.GetOutputPort("theta_hat").Eval(root), float)
    summary = summarize(case, built, identifier, outcome, t, state, desired, torque,
                        theta_final, events)
    summary["build_s"] = build_s
    return BalsiRun(summary, t, state, desired, torque, theta_hat, events)


def compare_arm(case: ArmBalsiCase, identifiers=IDENTIFIERS) -> dict:
    """Summaries of ``case`` with each identifier, keyed by identifier."""
    return {ident: run_arm_case(case, ident).summary for ident in identifiers}


@dataclass(frozen=True)
class BalsiArmConfig:
    """BaLSI on the 7-DOF Baxter arm: the case and the unknowns; ``None`` keeps the
    case's default (:func:`armlab.diagrams.balsi_arm_cases.make_arm_case`).

    Attributes:
        case: ``"pick-place"`` or ``"energy-optimal"``.
        identifiers: a subset of ``"balsi"``, ``"none"``, ``"slotine-li"``,
            ``"exact"``.
        payload_kg: the unknown payload's mass, kg (default 1 kg on Baxter, the same
            fraction of the arm's mass on another arm: armlab.diagrams.balsi_scale).
        payload_com: its centre of mass in the gripper frame, m (3 values).
        model_error: relative error of the model's link masses (default +0.3, +30 %).
        B: the energy-optimal rates of (2.9), 1/s^C_i (default: SNOPT on the model,
            in-process).
        options: the arm (:class:`armlab.models.options.ModelOptions`; default
            Baxter's right arm). Any serial arm runs the pick-place case on its
            generic joint-space path, the payload at the chain's end effector; the
            energy-optimal case needs the seed's S-curve (Baxter only).

    Raises:
        ArmlabInputError: an unknown case or identifier, or no identifier.
    """

    case: str = "pick-place"
    identifiers: tuple = ("balsi",)
    payload_kg: float | None = None
    payload_com: tuple | None = None
    model_error: float | None = None
    B: tuple | None = None
    options: ModelOptions | None = None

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
        """The validated case (:func:`armlab.diagrams.balsi_arm_cases.make_arm_case`),
        sized to the arm of ``options`` (armlab.diagrams.balsi_scale: its default
        payload and Theta's payload follow the arm's mass and length)."""
        scale = None
        if self.options is not None:
            scale = arm_scale(arm_model(self.options)[0])
        return make_arm_case(self.case, payload_kg=self.payload_kg,
                             payload_com=self.payload_com, model_error=self.model_error,
                             B=None if self.B is None else tuple(self.B), scale=scale)


@dataclass
class BalsiArmResult:
    """One run per identifier.

    Attributes:
        case: the case that ran.
        runs: the runs by identifier; each summary has ``base_parameters`` (the
            URDF's base parameters: combinations of link masses in kg, first moments
            in kg m and inertias in kg m^2),
            ``torque_prediction_rms_Nm`` and ``torque_rms_Nm`` (N m),
            ``torque_prediction_rel`` (relative to the identified part of the torque,
            ``identified_torque_rms_Nm``; armlab.scoring.torque_prediction), the
            trigger times (s) and the tracking errors (rad).
    """

    case: object
    runs: dict

    def to_json(self) -> dict:
        """One run: its summary without the events; several: ``runs`` by name."""
        def one(run):
            s = dict(run.summary)
            s.pop("events", None)
            return finite_or_none(s)

        if len(self.runs) == 1:
            return one(next(iter(self.runs.values())))
        return {"case": self.case.name, "arm": self.arm_tag, "identifier": "all",
                "runs": {k: one(r) for k, r in self.runs.items()}}

    @property
    def arm_tag(self) -> str:
        """``"baxter"`` for a Baxter arm, else the chain's name."""
        arm = next(iter(self.runs.values())).summary["arm"]
        return "baxter" if arm in ("right", "left") else arm

    def write(self, out: str | Path) -> list[str]:
        """``balsi_<arm>_<case>_<identifier>.json`` and ``.npz`` per run into folder
        ``out`` (``<arm>``: ``baxter`` or the chain's name); returns the names."""
        out = Path(out)
        files = []
        for ident, run in self.runs.items():
            tag = "".join(c if c.isalnum() or c in "-_" else "_" for c in self.arm_tag)
            stem = f"balsi_{tag}_{self.case.name}_{ident}"
            atomic_save_npz(out / f"{stem}.npz", t=run.t, state=run.state,
                            desired=run.desired, torque=run.torque,
                            theta_hat=run.theta_hat)
            s = finite_or_none(dict(run.summary))
            s["events"] = [ev.as_dict() for ev in run.events]
            write_result_json(out / f"{stem}.json", s)
            files += [f"{stem}.npz", f"{stem}.json"]
        return files


def run_balsi_arm(config: BalsiArmConfig = BalsiArmConfig()) -> BalsiArmResult:
    """Simulate the case once per identifier: the certainty-equivalence controller
    (4.41) on the base-parameter model, its estimate from BaLSI ((4.8)-(4.10),
    (4.20)/(4.22) on the chain's momentum regressor), none, Slotine-Li, or exact."""
    case = config.arm_case()
    return BalsiArmResult(case, {ident: run_arm_case(case, ident, config.options)
                                 for ident in config.identifiers})


__all__ = ["BalsiArmConfig", "BalsiArmResult", "IDENTIFIERS", "compare_arm",
           "make_simulator", "run_arm_case", "run_balsi_arm"]
