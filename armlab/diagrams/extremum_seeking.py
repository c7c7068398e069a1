"""The extremum-seeking loop of Fig. 2.7 as a diagram, and the runner that drives it
to its stopping rule: :class:`~armlab.optimization.extremum_seeking.ExtremumSeeker`
<-> a cost block (:class:`~armlab.optimization.extremum_seeking.StaticMap`, or any
system with a ``B`` input and a ``cost`` output), one iteration per time unit.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from pydrake.systems.framework import DiagramBuilder, System

from armlab.diagrams.built import BuiltDiagram, add_loggers
from armlab.diagrams.simulate import run_simulation
from armlab.optimization.es_design import ESDesign
from armlab.optimization.extremum_seeking import ExtremumSeeker, StaticMap


@dataclass
class ESResult:
    B_hat: np.ndarray
    iterations: int
    evaluations: int
    stopped: str
    history_B: np.ndarray
    history_B_hat: np.ndarray
    history_E: np.ndarray
    history_mean: np.ndarray
    wall_s: float
    outcome: dict
    gain_adaptation: dict
    settling: dict | None = None



@dataclass(frozen=True)
class ESHandles:
    """What an ES run needs besides its systems: its design
    (:class:`~armlab.optimization.es_design.ESDesign`)."""

    design: object

def make_es_diagram(design: ESDesign, fn) -> BuiltDiagram:
    """Fig. 2.7 as a Diagram: ExtremumSeeker <-> StaticMap(fn), with named loggers.

    ``fn`` may also be a cost system itself (input 0: B, output 0: cost, and an
    ``evaluations`` count), e.g. the executed-motion block
    :class:`armlab.diagrams.executed_cost.ExecutedEnergyBlock`.

    Returns:
        A :class:`~armlab.diagrams.built.BuiltDiagram` with systems ``es`` and
        ``cost``, loggers ``B``, ``B_hat``, ``cost``, ``running_mean`` (one sample per
        iteration) and the exported output ``B_hat``.
    """
    builder = DiagramBuilder()
    es = builder.AddNamedSystem("es", ExtremumSeeker(design))
    cost = builder.AddNamedSystem("cost", fn if isinstance(fn, System) else
                                  StaticMap(fn, design.n))
    builder.Connect(es.GetOutputPort("B"), cost.get_input_port(0))
    builder.Connect(cost.get_output_port(0), es.get_input_port(0))
    if cost.HasInputPort("iteration"):  # a block that keys its noise on l
        builder.Connect(es.GetOutputPort("iteration"), cost.GetInputPort("iteration"))
    logs = add_loggers(builder, (("B", es.GetOutputPort("B")), ("B_hat", es.GetOutputPort("B_hat")),
                       ("cost", cost.get_output_port(0)),
                       ("running_mean", es.GetOutputPort("running_mean"))), 1.0)
    builder.ExportOutput(es.GetOutputPort("B_hat"), "B_hat")
    diagram = builder.Build()
    diagram.set_name("extremum_seeking")
    return BuiltDiagram(diagram, {"es": es, "cost": cost}, logs, ESHandles(design))


#: iterations per simulator call (a whole number of windows): often enough for a
#: progress bar, rarely enough that the re-initialization of each call (one extra
#: cost evaluation) stays below 0.5 % of the evaluations
CHUNK_ITERATIONS = 256


def run_es(design: ESDesign, fn, progress=None) -> ESResult:
    """Run the ES diagram until its stopping rule (or the iteration cap) ends it."""
    built = make_es_diagram(design, fn)
    diagram, es = built.diagram, built["es"]
    start = time.perf_counter()
    simulator = None
    outcome = None
    # advance in chunks of whole windows so a progress bar can follow; the ES system's
    # own termination event stops the run as soon as the stopping rule holds
    # (the update itself fails on a non-finite cost, and projection bounds Bhat, so no
    # per-step watch is needed)
    chunk = float(design.window * max(1, math.ceil(CHUNK_ITERATIONS / design.window)))
    while True:
        outcome, simulator = run_simulation(diagram, chunk, (), simulator=simulator)
        ctx = es.GetMyContextFromRoot(simulator.get_context())
        if progress is not None:
            progress(es.iterations(ctx))
        if outcome.status != "ok" or es.stopped(ctx):
            break
    wall = time.perf_counter() - start
    root = simulator.get_context()
    ctx = es.GetMyContextFromRoot(root)

    def data(name):
        return built.log(name, root).data().T

    hB, hBh, hE, hM = data("B"), data("B_hat"), data("cost"), data("running_mean")
    it = es.iterations(ctx)
    reason = ("diverged: " + str(outcome.reason) if outcome.status != "ok" else
              "iteration cap" if it >= design.max_iterations else "stopping rule")
    return ESResult(es.GetOutputPort("B_hat").Eval(ctx).copy(), it, built["cost"].evaluations,
                    reason, hB, hBh, hE[:, 0], hM[:, 0], wall, outcome.as_dict(),
                    es.gain_adaptation(ctx), es.settling(ctx))
