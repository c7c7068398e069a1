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
    """How a run ended: ``status`` is ``"ok"`` or ``"diverged"``.

    ``watch`` names the watch that stopped it (None: it ran to the end, or the
    integrator failed) and ``finite`` whether that watch's value was still finite (a
    bound crossed) or not (a blow-up).
    """

    status: str
    t_end: float
    reason: str | None = None
    wall_s: float = 0.0
    extra: dict = field(default_factory=dict)
    watch: str | None = None
    finite: bool = True

    def as_dict(self) -> dict:
        return {"status": self.status, "t_end_s": self.t_end, "divergence_reason": self.reason,
                "wall_s": self.wall_s}


def violation(watches, root_context) -> tuple | None:
    """(watch name, sentence, finite) of the first watch that is non-finite or out of
    bounds, or None."""
    for w in watches:
        x = np.asarray(w.value(root_context), dtype=float)
        if x.size == 0:
            continue
        # one reduction: the largest |x| is NaN or inf exactly when some entry is
        worst = float(np.abs(x).max())
        if not math.isfinite(worst):
            return w.name, f"{w.name} is not finite", False
        if worst > w.bound:
            return w.name, f"|{w.name}| reached {worst:.4g} > bound {w.bound:.4g}", True
    return None


def first_violation(watches, root_context) -> str | None:
    """The first watch that is non-finite or out of bounds, as a sentence, or None."""
    v = violation(watches, root_context)
    return None if v is None else v[1]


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
    reason: list[tuple] = []

    def monitor(ctx):
        v = violation(watches, ctx)
        if v is None:
            return EventStatus.Succeeded()
        reason.append(v)
        return EventStatus.ReachedTermination(diagram, v[1])

    simulator.set_monitor(monitor)
    start = time.perf_counter()
    v = violation(watches, root)
    if v is None:
        try:
            simulator.Initialize()
            simulator.AdvanceTo(t0 + duration)
        except RuntimeError as exc:  # e.g. the integrator's step size went to zero
            reason.append((None, f"simulation failed: {str(exc).splitlines()[0]}", True))
    else:
        reason.append(v)
    simulator.clear_monitor()
    wall = time.perf_counter() - start
    t_end = simulator.get_context().get_time()
    if reason:
        watch, why, finite = reason[0]
        return SimulationOutcome("diverged", t_end, why, wall, watch=watch,
                                 finite=finite), simulator
    return SimulationOutcome("ok", t_end, None, wall), simulator


def period_stop(watches, t: float, x, stepped: bool) -> tuple | None:
    """What stops a run stepped outside a Simulator at the period end ``t`` with state
    ``x``: ``(t, (watch, why, finite))`` for a failed step (``stepped`` False: the
    plant state is not finite) or a watch :func:`violation` reports on ``(t, x)``, else
    None (what :func:`stop_outcome` reads)."""
    v = violation(watches, (t, x)) if stepped else (
        "plant state", "plant state is not finite", False)
    return None if v is None else (t, v)


def stop_outcome(stop, duration: float, wall: float) -> SimulationOutcome:
    """The outcome of a run stepped outside a Simulator: ``ok`` at ``duration``, or
    ``diverged`` at ``stop = (t_end, (watch, why, finite))``, what :func:`violation`
    reported."""
    if stop is None:
        return SimulationOutcome("ok", float(duration), None, wall)
    t_end, (watch, why, finite) = stop
    return SimulationOutcome("diverged", float(t_end), why, wall, watch=watch, finite=finite)
