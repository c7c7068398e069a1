"""One way to run a diagram that may blow up: stop as soon as divergence is certain.

Every experiment (delay, BaLSI, ...) simulates through :func:`run_simulation`, which
installs a Simulator monitor checking a list of :class:`Watch` es after every step.
A non-finite value or a value past its stated bound stops the run at once with
status ``"diverged"`` and the time, so an unstable case costs no more wall time than
a stable one and never floods the results with NaN. An integrator failure (step size
driven to zero) is reported the same way.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import EventStatus

from armlab.validation import positive_float


@dataclass(frozen=True)
class Watch:
    """A quantity to watch: ``value(root_context)`` must stay finite and within ``bound``.

    Attributes:
        name: what it is, e.g. ``"plant state"``, used in the divergence reason.
        value: function of the diagram's root context returning an array.
        bound: largest allowed absolute entry (inf: only finiteness is checked).
    """

    name: str
    value: Callable
    bound: float = math.inf


def watch_port(name: str, system, port, bound: float = math.inf) -> Watch:
    """Watch an output port of ``system`` (e.g. a controller's torque)."""
    return Watch(name, lambda root: port.Eval(system.GetMyContextFromRoot(root)), bound)


def watch_state(name: str, system, bound: float = math.inf) -> Watch:
    """Watch the whole (continuous or discrete) state of ``system``."""

    def value(root):
        ctx = system.GetMyContextFromRoot(root)
        if ctx.num_continuous_states():
            return ctx.get_continuous_state_vector().CopyToVector()
        return np.concatenate([ctx.get_discrete_state(i).value()
                               for i in range(ctx.num_discrete_state_groups())] or [np.zeros(0)])

    return Watch(name, value, bound)


@dataclass
class SimulationOutcome:
    """How a run ended: ``status`` is ``"ok"`` or ``"diverged"``."""

    status: str
    t_end: float
    reason: str | None = None
    wall_s: float = 0.0
    extra: dict = field(default_factory=dict)

    def as_dict(self) -> dict:
        return {"status": self.status, "t_end_s": self.t_end, "divergence_reason": self.reason,
                "wall_s": self.wall_s}


def first_violation(watches, root_context) -> str | None:
    """The first watch that is non-finite or out of bounds, as a sentence, or None."""
    for w in watches:
        x = np.asarray(w.value(root_context), dtype=float)
        if x.size == 0:
            continue
        # one reduction: the largest |x| is NaN or inf exactly when some entry is
        worst = float(np.abs(x).max())
        if not math.isfinite(worst):
            return f"{w.name} is not finite"
        if worst > w.bound:
            return f"|{w.name}| reached {worst:.4g} > bound {w.bound:.4g}"
    return None


def run_simulation(diagram, duration: float, watches=(), context=None,
                   simulator: Simulator | None = None) -> tuple[SimulationOutcome, Simulator]:
    """Simulate ``diagram`` for ``duration`` s, stopping at the first divergence.

    Args:
        diagram: the Diagram.
        duration: simulated seconds (> 0).
        watches: :class:`Watch` es checked after every simulator step.
        context: initial root context (default: the diagram's default context).
        simulator: an existing Simulator to reuse (its context is used).

    Returns:
        (outcome, simulator); loggers in the diagram hold the trajectory up to
        ``outcome.t_end`` either way.
    """
    duration = positive_float("duration", duration)
    if simulator is None:
        simulator = Simulator(diagram, context) if context is not None else Simulator(diagram)
    root = simulator.get_mutable_context()
    t0 = root.get_time()
    reason: list[str] = []

    def monitor(ctx):
        why = first_violation(watches, ctx)
        if why is None:
            return EventStatus.Succeeded()
        reason.append(why)
        return EventStatus.ReachedTermination(diagram, why)

    simulator.set_monitor(monitor)
    start = time.perf_counter()
    why = first_violation(watches, root)
    if why is None:
        try:
            simulator.Initialize()
            simulator.AdvanceTo(t0 + duration)
        except RuntimeError as exc:  # e.g. the integrator's step size went to zero
            reason.append(f"simulation failed: {str(exc).splitlines()[0]}")
    else:
        reason.append(why)
    simulator.clear_monitor()
    wall = time.perf_counter() - start
    t_end = simulator.get_context().get_time()
    if reason:
        return SimulationOutcome("diverged", t_end, reason[0], wall), simulator
    return SimulationOutcome("ok", t_end, None, wall), simulator
