"""Running the executed motion's Drake reference
(:func:`armlab.diagrams.executed_motion_drake.make_executed_motion_diagram`) for the
motion's duration, with a watch on the plant's state, and reading its energy meter."""

from __future__ import annotations

import time

import numpy as np
from pydrake.systems.analysis import ResetIntegratorFromFlags

from armlab.diagrams.executed_motion import ExecutedMotion, ExecutedResult
from armlab.diagrams.executed_motion_drake import make_executed_motion_diagram
from armlab.simulation.simulate import run_simulation, watch_state


def run_drake_motion(motion: ExecutedMotion, B, integrator: str = "radau3",
                     accuracy: float = 1e-6, max_step: float | None = None) -> ExecutedResult:
    """Simulate :func:`make_executed_motion_diagram` for the motion's duration."""
    from pydrake.systems.analysis import Simulator

    built = make_executed_motion_diagram(motion, B)
    ctx = built.initial_context()
    sim = Simulator(built.diagram, ctx)
    integ = ResetIntegratorFromFlags(sim, integrator, max_step or motion.tracking.period)
    integ.set_target_accuracy(accuracy)
    start = time.perf_counter()
    outcome, sim = run_simulation(built.diagram, motion.duration,
                                  [watch_state("plant state", built.plant, 1e3)], simulator=sim)
    wall = time.perf_counter() - start
    root = sim.get_context()
    meter = built["meter"]
    mctx = meter.GetMyContextFromRoot(root)
    energy = meter.GetOutputPort("energy").Eval(mctx)
    true = meter.GetOutputPort("true_energy").Eval(mctx)
    err = meter.GetOutputPort("max_error").Eval(mctx)
    sat = float(meter.GetOutputPort("saturated_periods").Eval(mctx)[0])
    x = built.plant.GetMyContextFromRoot(root).get_continuous_state_vector().CopyToVector()
    ok = outcome.status == "ok"
    return ExecutedResult(float(energy.sum()) if ok else float("inf"), energy.copy(),
                          float(true.sum()) if ok else float("inf"), float(err.max()),
                          err.copy(), sat > 0, sat / motion.K,
                          outcome.status, outcome.t_end, float(np.abs(x[motion.n:]).max()),
                          wall, {"integrator": integrator, "accuracy": accuracy,
                                 "steps": integ.get_num_steps_taken()})
