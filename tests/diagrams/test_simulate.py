"""The shared divergence mechanism."""

import math

import numpy as np
import pytest
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LinearSystem

from armlab.simulation.simulate import Watch, run_simulation, watch_state


def _first_order(a: float):
    builder = DiagramBuilder()
    sys = builder.AddNamedSystem("x", LinearSystem([[a]], np.zeros((1, 0)), [[1.0]], np.zeros((1, 0))))
    diagram = builder.Build()
    ctx = diagram.CreateDefaultContext()
    sys.GetMyMutableContextFromRoot(ctx).SetContinuousState([1.0])
    return diagram, sys, ctx


def test_stable_run_is_ok():
    diagram, sys, ctx = _first_order(-1.0)
    outcome, sim = run_simulation(diagram, 5.0, [watch_state("x", sys, 10.0)], context=ctx)
    assert outcome.status == "ok" and outcome.t_end == pytest.approx(5.0)
    assert outcome.reason is None


def test_unstable_run_stops_at_the_bound():
    diagram, sys, ctx = _first_order(+2.0)
    outcome, sim = run_simulation(diagram, 100.0, [watch_state("x", sys, 1e3)], context=ctx)
    assert outcome.status == "diverged"
    # |x| = e^{2t} passes 1e3 at t = ln(1e3)/2 = 3.45 s; stops within one step of it
    assert math.log(1e3) / 2 <= outcome.t_end < math.log(1e3) / 2 + 0.5
    assert "bound" in outcome.reason
    assert outcome.watch == "x" and outcome.finite  # a bound crossed, not a blow-up


def test_non_finite_is_divergence():
    diagram, sys, ctx = _first_order(-1.0)
    calls = []

    def value(root):
        calls.append(1)
        return np.array([np.nan]) if len(calls) > 3 else np.array([0.0])

    outcome, _ = run_simulation(diagram, 10.0, [Watch("fake", value)], context=ctx)
    assert outcome.status == "diverged" and "not finite" in outcome.reason
    assert outcome.t_end < 10.0
    assert outcome.watch == "fake" and not outcome.finite


@pytest.mark.parametrize("bounds,fired", [((50.0, 10.0), "b"), ((10.0, 50.0), "a")])
def test_the_outcome_names_the_watch_that_fired(bounds, fired):
    """|x| = e^{2t} grows through both bounds: the watch with the lower one fires."""
    diagram, sys, ctx = _first_order(+2.0)
    watches = [watch_state(name, sys, b) for name, b in zip("ab", bounds)]
    outcome, _ = run_simulation(diagram, 100.0, watches, context=ctx)
    assert outcome.status == "diverged" and outcome.watch == fired and outcome.finite


def test_bad_duration():
    from armlab.errors import ArmlabInputError

    diagram, sys, ctx = _first_order(-1.0)
    with pytest.raises(ArmlabInputError, match="duration"):
        run_simulation(diagram, -1.0, context=ctx)
