"""The predictor as its own block (3.7): fix its inputs, advance, read P."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from armlab.controllers.predictor import make_predictor
from armlab.controllers.predictor_system import PredictorSystem
from armlab.errors import ArmlabInputError
from armlab.models.dynamics import ArmDynamics

TS, N = 0.01, 20


@pytest.fixture(scope="module")
def dyn():
    return ArmDynamics("right")


def _state(dyn, seed=0):
    rng = np.random.default_rng(seed)
    lo, hi = dyn.sampling_bounds()
    q = rng.uniform(0.8 * lo, 0.8 * hi)
    return np.concatenate([q, rng.uniform(-0.3, 0.3, dyn.n)])


@pytest.mark.parametrize("name", ["rollout", "integral"])
def test_block_alone_steps_its_scheme_once_per_period(dyn, name):
    """With fixed inputs the block's output at t_k is the scheme stepped k + 1 times
    from its initial state with the same inputs: P at t_k is computed from t_k's inputs,
    and the update at t_k stores exactly that step."""
    x0, u0 = _state(dyn), dyn.gravity(_state(dyn)[:7])
    x, u = _state(dyn, 1), 0.9 * u0
    block = PredictorSystem(make_predictor(name, dyn, TS, N), TS, x0, u0)
    ctx = block.CreateDefaultContext()
    block.GetInputPort("measured_state").FixValue(ctx, x)
    block.GetInputPort("sent_torque").FixValue(ctx, u)
    ref = make_predictor(name, dyn, TS, N)
    s = ref.initial_state(x0, u0)
    sim = Simulator(block, ctx)
    sim.Initialize()
    for k in range(5):
        expected = ref.step(s, x, u)
        if k > 0:  # the simulator stops at t_k before t_k's update
            sim.AdvanceTo(k * TS)
        got = block.GetOutputPort("predicted_state").Eval(sim.get_context())
        np.testing.assert_allclose(got, expected, rtol=0, atol=1e-13)


def test_at_rest_under_the_holding_torque_it_predicts_rest(dyn):
    q = _state(dyn)[:7]
    x = np.concatenate([q, np.zeros(7)])
    hold = dyn.gravity(q)
    block = PredictorSystem(make_predictor("rollout", dyn, TS, N), TS, x, hold)
    ctx = block.CreateDefaultContext()
    block.GetInputPort("measured_state").FixValue(ctx, x)
    block.GetInputPort("sent_torque").FixValue(ctx, hold)
    p = block.GetOutputPort("predicted_state").Eval(ctx)
    np.testing.assert_allclose(p, x, rtol=0, atol=1e-9)


def test_ports_are_named_and_a_wrong_period_is_refused(dyn):
    scheme = make_predictor("rollout", dyn, TS, N)
    x0 = np.zeros(14)
    block = PredictorSystem(scheme, TS, x0, np.zeros(7))
    assert [block.get_input_port(i).get_name() for i in range(2)] == ["measured_state",
                                                                      "sent_torque"]
    assert block.get_output_port(0).get_name() == "predicted_state"
    with pytest.raises(ArmlabInputError, match="period"):
        PredictorSystem(scheme, 0.02, x0, np.zeros(7))
    with pytest.raises(ArmlabInputError, match="initial state"):
        PredictorSystem(scheme, TS, np.zeros(13), np.zeros(7))
