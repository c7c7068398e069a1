"""Running the extremum-seeking diagram of Fig. 2.7
(:func:`armlab.diagrams.extremum_seeking.make_es_diagram`) to its stopping rule."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from armlab.diagrams.extremum_seeking import make_es_diagram
from armlab.optimization.es_design import ESDesign
from armlab.simulation.simulate import run_simulation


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
