"""Running a Chapter 4 diagram (:mod:`armlab.diagrams.balsi`) through the shared
divergence mechanism (:mod:`armlab.simulation.simulate`): its logs and its summary
(:mod:`armlab.scoring.balsi`)."""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from armlab.diagrams.balsi import (
    balsi_watches,
    check_identifier,
    make_balsi_diagram,
    make_simulator,
)
from armlab.diagrams.balsi_cases import BalsiCase
from armlab.simulation.simulate import run_simulation
from armlab.scoring.balsi import summarize


@dataclass
class BalsiRun:
    """One BaLSI simulation (two-link or any arm): ``summary`` (JSON-ready), the logged
    trajectories, the identifier's events and (two-link) the Lyapunov function V."""

    summary: dict
    t: np.ndarray
    state: np.ndarray
    desired: np.ndarray
    torque: np.ndarray
    theta_hat: np.ndarray
    events: tuple
    V: np.ndarray | None = None


def run_case(case: BalsiCase, identifier: str = "balsi", duration: float | None = None) -> BalsiRun:
    """Simulate ``case`` with ``identifier`` for ``duration`` s (default ``case.duration``)."""
    check_identifier(identifier)
    duration = case.duration if duration is None else duration
    start = time.perf_counter()
    built = make_balsi_diagram(case, identifier)
    simulator = make_simulator(built, case)
    build_s = time.perf_counter() - start
    outcome, simulator = run_simulation(built.diagram, duration, balsi_watches(built),
                                        simulator=simulator)
    root = simulator.get_context()
    logs = {k: built.log(k, root) for k in built.loggers}
    t = logs["state"].sample_times()
    state = logs["state"].data().T
    desired = logs["desired"].data().T
    torque = logs["torque"].data().T
    theta_hat = logs["theta_hat"].data().T
    E = state - desired[:, :4]
    P_V = case.P_V
    V = np.einsum("ti,ij,tj->t", E, P_V, E)
    events = ()
    ident = built.systems.get("identifier")
    if ident is not None:
        events = ident.events(ident.GetMyContextFromRoot(root))
    theta_final = np.asarray(built.diagram.GetOutputPort("theta_hat").Eval(root), float)
    summary = summarize(case, identifier, outcome, t, E, torque, theta_hat, theta_final,
                        built.handles.theta_true, events)
    summary["build_s"] = build_s
    return BalsiRun(summary, t, state, desired, torque, theta_hat, events, V)
