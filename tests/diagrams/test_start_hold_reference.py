"""The generic path's start hold and the local loop's hold on the predicted state:
what they are, when they are on (never by default on Baxter's pick-and-place path),
and the reference's timing (P(t_k) reaches the robot with tau_k)."""

from pathlib import Path

import numpy as np
import pytest

from armlab.diagrams.delay import make_delay_diagram
from armlab.diagrams.delay_config import DelayConfig
from armlab.simulation.delay import simulate_delay
from armlab.paths.pick_place import HeldPath, PickPlacePath, default_path
from armlab.errors import ArmlabInputError
from armlab.models.dynamics import ArmDynamics
from armlab.models.options import ModelOptions

SIX = ModelOptions(urdf=Path(__file__).resolve().parents[1] / "data" / "six_dof_arm.urdf")


@pytest.mark.parametrize("hold", [0.0, 0.5, 1.0])
def test_a_held_path_is_the_motion_shifted_and_at_rest_before(hold):
    motion = PickPlacePath()
    path = HeldPath(motion, hold)
    assert path.duration == pytest.approx(hold + motion.duration, abs=1e-12)
    for t in (0.0, 0.3 * hold, hold, hold + 1.7, hold + motion.duration + 0.5):
        a, b = path.sample(t), motion.sample(t - hold)
        np.testing.assert_array_equal(a.q, b.q)
        np.testing.assert_array_equal(a.v, b.v)
    before = path.sample(0.5 * hold)
    np.testing.assert_allclose(before.q, motion.start, rtol=0, atol=1e-12)
    np.testing.assert_allclose(before.v, 0.0, atol=1e-12)
    Q, V, A = path.sample_many([hold + 2.0])
    np.testing.assert_array_equal(Q[0], motion.q(2.0))


@pytest.mark.parametrize("hold", [-0.1, float("nan"), True])
def test_a_bad_hold_is_one_line(hold):
    with pytest.raises(ArmlabInputError, match="start-hold") as info:
        HeldPath(PickPlacePath(), hold)
    assert "\n" not in str(info.value)


@pytest.mark.parametrize("arm,options,held", [("right", ModelOptions(), False),
                                              ("left", ModelOptions(), True),
                                              ("right", SIX, True)])
def test_the_hold_is_the_assumed_delay_except_on_the_seeds_path(arm, options, held):
    cfg = DelayConfig.of(0.4, "rollout", arm=arm, options=options, assumed_delay=0.3)
    dyn = ArmDynamics(arm, options)
    path = cfg.path(dyn)
    assert isinstance(path, HeldPath) == held
    if held:
        assert path.hold == pytest.approx(0.3, abs=0) and path.motion.duration == 6.0
    else:
        assert isinstance(path, PickPlacePath) and path.duration == 6.0
    explicit = (DelayConfig.of(0.4, "rollout", arm=arm, options=options,
                                      start_hold=0.7)).path(dyn)
    assert explicit.hold == 0.7
    assert not isinstance((DelayConfig.of(0.4, "rollout", options=options,
                                                 arm=arm, start_hold=0.0)).path(dyn), HeldPath)
    assert default_path(dyn).duration == 6.0


@pytest.mark.parametrize("arm,options,mode,on", [
    ("right", ModelOptions(), None, False), ("right", ModelOptions(), "on", True),
    ("left", ModelOptions(), None, True), ("right", SIX, None, True),
    ("right", SIX, "off", False)])
def test_the_reference_line_exists_where_the_design_says(arm, options, mode, on):
    built = make_delay_diagram(DelayConfig.of(0.1, design="robust", arm=arm, options=options,
                                           local_reference=mode))
    assert ("reference_delay" in built.systems) == on
    assert (built.config["local_stiffness_Nm_rad"] is not None) == on
    assert "reference_delay" not in make_delay_diagram(DelayConfig.of(
        0.1, design="seed", options=options, arm=arm, local_reference="on")).systems


def test_the_prediction_reaches_the_robot_with_the_torque_computed_from_it():
    """The reference the local loop holds on [t_j, t_j + Ts) is P(t_j - D), the
    prediction kappa acted on when it computed the torque applied then."""
    D, T = 0.05, 0.01
    built = make_delay_diagram(DelayConfig.of(D, design="robust", options=SIX,
                                           model_error=0.1))
    ctx = built.initial_context()
    run = simulate_delay(built, 0.3, context=ctx)
    N = built.config["delay_steps"]
    assert N == round(D / T)
    line = built.systems["reference_delay"]
    arrived = line.get_output_port().Eval(line.GetMyContextFromRoot(ctx))
    # the run stops at t_K before that instant's discrete update: the robot holds the
    # reference of the last period [t_K - Ts, t_K), P(t_K - Ts - D), the prediction
    # kappa acted on for the torque applied over that period
    t_last = run.t[-1] - T
    j = int(np.flatnonzero(np.isclose(run.t_hold, t_last - D, rtol=0, atol=1e-9))[0])
    k = int(np.flatnonzero(np.isclose(run.t_hold, t_last, rtol=0, atol=1e-9))[0])
    np.testing.assert_array_equal(built.systems["delay"].get_output_port().Eval(
        built.systems["delay"].GetMyContextFromRoot(ctx)), run.commanded[j])
    assert k == j + N
    np.testing.assert_allclose(arrived, run.prediction[j], rtol=0, atol=1e-12)
    assert not np.allclose(run.prediction[j], run.prediction[j - 1], rtol=0, atol=1e-9)


def test_an_adaptive_loop_keeps_the_path_moving_from_zero_and_no_reference():
    cfg = DelayConfig.of(0.5, design="robust", adaptive="balsi", options=SIX)
    assert not isinstance(cfg.path(ArmDynamics("right", SIX)), HeldPath)
    assert not cfg.local_reference_on(False)
    assert DelayConfig.of(0.5, design="robust", options=SIX).local_reference_on(False)
    with pytest.raises(ArmlabInputError, match="local reference"):
        DelayConfig.of(0.5, design="robust", local_reference="sometimes")
