"""Diagrams of the Chapter 4 experiments and one runner for all three identifiers.

``make_balsi_diagram(case, identifier)`` wires the two-link plant, the reference, the
controller and (for ``"balsi"``) the identifier:

* ``"balsi"``: backstepping law (4.41) + :class:`BalsiIdentifier` (event-triggered);
* ``"none"``: backstepping law (4.41) with ``theta_hat = theta_hat_0`` forever;
* ``"slotine-li"``: the classical adaptive law (armlab.controllers.slotine_li).

``run_case`` simulates through armlab.diagrams.simulate.run_simulation (the shared
divergence mechanism) and returns a JSON-ready summary plus the logged trajectories.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator, SimulatorConfig
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput

from armlab.controllers.backstepping import BacksteppingController
from armlab.controllers.balsi import BalsiIdentifier
from armlab.controllers.references import JointReference, constant, seed_tracking
from armlab.controllers.slotine_li import SlotineLiController
from armlab.diagrams.balsi_cases import SEED_FIRST_TRIGGER_S, BalsiCase
from armlab.diagrams.simulate import Watch, run_simulation
from armlab.errors import ArmlabInputError
from armlab.models.two_link import add_two_link, lumped_parameters

IDENTIFIERS = ("balsi", "none", "slotine-li")
#: Divergence bounds: far beyond anything a 1 m, 3 kg arm does under control.
RATE_BOUND = 50.0          # rad/s
TORQUE_BOUND = 1e4         # N m
#: A switch of the estimate: an event that moves it by more than this (infinity norm,
#: relative to 1 + |theta_hat|). Integration error alone moves it by ~1e-7 (tests).
SWITCH_RTOL = 1e-4
#: Settled: |E| (rad, rad/s) stays below this from the settle time on.
SETTLE_TOL = 1e-2


@dataclass
class BalsiDiagram:
    diagram: object
    plant: MultibodyPlant
    reference: JointReference
    controller: object
    identifier: object | None
    loggers: dict
    theta_true: np.ndarray
    gravity: np.ndarray


def check_identifier(identifier: str) -> str:
    if identifier not in IDENTIFIERS:
        raise ArmlabInputError(
            f"unknown identifier {identifier!r}; choose from {', '.join(IDENTIFIERS)}")
    return identifier


def make_balsi_diagram(case: BalsiCase, identifier: str = "balsi") -> BalsiDiagram:
    """The closed loop of ``case`` with ``identifier`` (see the module docstring)."""
    check_identifier(identifier)
    builder = DiagramBuilder()
    plant = builder.AddNamedSystem("plant", MultibodyPlant(0.0))
    add_two_link(plant)
    plant.Finalize()
    lumped = lumped_parameters(plant)
    b = lumped.gravity
    traj = constant(case.q_target) if case.name == "regulation" else seed_tracking
    reference = builder.AddNamedSystem("reference", JointReference(traj))
    ident = None
    if identifier == "slotine-li":
        controller = builder.AddNamedSystem("controller", SlotineLiController(
            b, case.theta0, lam=case.sl_lambda, kd=case.sl_kd, gamma=case.sl_gamma))
        theta_port = controller.GetOutputPort("theta_hat")
    else:
        controller = builder.AddNamedSystem(
            "controller", BacksteppingController(b, case.alpha, case.beta))
        if identifier == "balsi":
            ident = builder.AddNamedSystem("identifier", BalsiIdentifier(
                b, case.theta0, case.lower, case.upper, case.period, case.P_V, case.P_a,
                gamma=case.gamma, law=case.law, rank_rtol=case.rank_rtol))
            builder.Connect(plant.get_state_output_port(), ident.GetInputPort("state"))
            builder.Connect(controller.GetOutputPort("torque"), ident.GetInputPort("torque"))
            builder.Connect(reference.GetOutputPort("desired"), ident.GetInputPort("desired"))
            theta_port = ident.GetOutputPort("theta_hat")
        else:
            source = builder.AddNamedSystem("theta_hat_0", ConstantVectorSource(
                np.asarray(case.theta0, float)))
            theta_port = source.get_output_port()
        builder.Connect(theta_port, controller.GetInputPort("theta_hat"))
    builder.Connect(plant.get_state_output_port(), controller.GetInputPort("state"))
    builder.Connect(reference.GetOutputPort("desired"), controller.GetInputPort("desired"))
    builder.Connect(controller.GetOutputPort("torque"), plant.get_actuation_input_port())
    loggers = {}
    for name, port in (("state", plant.get_state_output_port()),
                       ("torque", controller.GetOutputPort("torque")),
                       ("theta_hat", theta_port),
                       ("desired", reference.GetOutputPort("desired"))):
        logger = LogVectorOutput(port, builder)
        logger.set_name(f"{name}_logger")
        loggers[name] = logger
    builder.ExportOutput(controller.GetOutputPort("torque"), "torque")
    builder.ExportOutput(theta_port, "theta_hat")
    diagram = builder.Build()
    diagram.set_name(f"balsi_{case.name}_{identifier}")
    return BalsiDiagram(diagram, plant, reference, controller, ident, loggers,
                        lumped.theta, b)


def make_simulator(parts: BalsiDiagram, case: BalsiCase) -> Simulator:
    """Simulator at the case's initial state, error-controlled RK3 at ``case.accuracy``."""
    simulator = Simulator(parts.diagram)
    ApplySimulatorConfig(SimulatorConfig(integration_scheme=case.integrator,
                                         accuracy=case.accuracy, max_step_size=0.1,
                                         use_error_control=True,
                                         publish_every_time_step=False), simulator)
    context = simulator.get_mutable_context()
    context.SetAccuracy(case.accuracy)   # witness isolation reads the context's accuracy
    pctx = parts.plant.GetMyMutableContextFromRoot(context)
    parts.plant.SetPositions(pctx, np.asarray(case.q0, float))
    parts.plant.SetVelocities(pctx, np.asarray(case.v0, float))
    return simulator


def _watches(parts: BalsiDiagram):
    plant, diagram = parts.plant, parts.diagram
    torque = diagram.GetOutputPort("torque")
    # Two watches cover everything: a non-finite angle or estimate shows in the torque.
    # (Each watch costs a port evaluation per step; this is the hot loop.)
    return [
        Watch("joint rate", lambda root: plant.GetVelocities(plant.GetMyContextFromRoot(root)),
              RATE_BOUND),
        Watch("torque", lambda root: torque.Eval(root), TORQUE_BOUND),
    ]


@dataclass
class BalsiRun:
    """One simulation: ``summary`` (JSON-ready) and the logged trajectories."""

    summary: dict
    t: np.ndarray
    state: np.ndarray
    desired: np.ndarray
    torque: np.ndarray
    theta_hat: np.ndarray
    V: np.ndarray
    events: tuple


def run_case(case: BalsiCase, identifier: str = "balsi", duration: float | None = None) -> BalsiRun:
    """Simulate ``case`` with ``identifier`` for ``duration`` s (default ``case.duration``)."""
    check_identifier(identifier)
    duration = case.duration if duration is None else duration
    start = time.perf_counter()
    parts = make_balsi_diagram(case, identifier)
    simulator = make_simulator(parts, case)
    build_s = time.perf_counter() - start
    outcome, simulator = run_simulation(parts.diagram, duration, _watches(parts),
                                        simulator=simulator)
    root = simulator.get_context()
    logs = {k: lg.FindLog(root) for k, lg in parts.loggers.items()}
    t = logs["state"].sample_times()
    state = logs["state"].data().T
    desired = logs["desired"].data().T
    torque = logs["torque"].data().T
    theta_hat = logs["theta_hat"].data().T
    E = state - desired[:, :4]
    P_V = case.P_V
    V = np.einsum("ti,ij,tj->t", E, P_V, E)
    events = ()
    if parts.identifier is not None:
        events = parts.identifier.events(parts.identifier.GetMyContextFromRoot(root))
    theta_final = np.asarray(parts.diagram.GetOutputPort("theta_hat").Eval(root), float)
    summary = summarize(case, identifier, outcome, t, E, torque, theta_hat, theta_final,
                        parts.theta_true, events)
    summary["build_s"] = build_s
    return BalsiRun(summary, t, state, desired, torque, theta_hat, V, events)


def count_switches(events, rtol: float = SWITCH_RTOL) -> int:
    """Events at which the estimate moved by more than ``rtol (1 + |theta|)`` (inf-norm)."""
    n = 0
    for ev in events:
        before, after = np.asarray(ev.theta_before), np.asarray(ev.theta_after)
        if np.max(np.abs(after - before)) > rtol * (1.0 + np.max(np.abs(before))):
            n += 1
    return n


def settle_time(t, err_norm, tol: float = SETTLE_TOL):
    """First time from which ``err_norm`` stays below ``tol`` to the end, or None."""
    above = np.flatnonzero(err_norm >= tol)
    if above.size == 0:
        return float(t[0])
    if above[-1] == len(t) - 1:
        return None
    return float(t[above[-1] + 1])


def summarize(case, identifier, outcome, t, E, torque, theta_hat, theta_final, theta_true,
              events) -> dict:
    err = np.linalg.norm(E, axis=1)
    e1 = np.linalg.norm(E[:, :2], axis=1)
    e2 = np.linalg.norm(E[:, 2:], axis=1)
    marks = [s for s in (1.0, 2.0, 5.0, 10.0, 15.0, 20.0) if t.size and s <= t[-1] + 1e-9]
    at = {f"{s:g}": float(np.interp(s, t, err)) for s in marks}
    summary = {
        "case": case.name,
        "identifier": identifier,
        "status": outcome.status,
        "t_end_s": float(outcome.t_end),
        "divergence_reason": outcome.reason,
        "wall_s": float(outcome.wall_s),
        "realtime_factor": float(outcome.t_end / outcome.wall_s) if outcome.wall_s > 0 else None,
        "p": int(theta_true.size),
        "theta_true": theta_true.tolist(),
        "theta_hat_0": list(case.theta0),
        "theta_hat_final": theta_final.tolist(),
        "theta_error_final": float(np.max(np.abs(theta_final - theta_true))),
        "trigger_times_s": [ev.time for ev in events],
        "trigger_reasons": [ev.reason for ev in events],
        "update_laws": [ev.law for ev in events],
        "update_ms": [ev.update_ms for ev in events],
        "switches": count_switches(events) if identifier == "balsi" else None,
        "switch_rtol": SWITCH_RTOL,
        "final_error_norm": float(err[-1]) if err.size else None,
        "final_position_error_norm": float(e1[-1]) if e1.size else None,
        "final_rate_error_norm": float(e2[-1]) if e2.size else None,
        "error_norm_at_s": at,
        "max_error_norm": float(err.max()) if err.size else None,
        "settle_time_s": settle_time(t, err) if outcome.status == "ok" else None,
        "settle_tol": SETTLE_TOL,
        "torque_peak_nm": np.max(np.abs(torque), axis=0).tolist() if torque.size else None,
        "seed_first_trigger_s": SEED_FIRST_TRIGGER_S[case.name],
        "samples": int(t.size),
    }
    return summary


if __name__ == "__main__":  # python -m armlab.diagrams.balsi [regulation|tracking] [identifier]
    import json
    import sys

    from armlab.diagrams.balsi_cases import make_case

    args = sys.argv[1:]
    result = run_case(make_case(args[0] if args else "regulation"),
                      args[1] if len(args) > 1 else "balsi")
    print(json.dumps(result.summary, indent=2, sort_keys=True))
