"""The switchable delay diagram: the seed design reproduces the seed diagram, timing of
the output delay, initial-line convention, bad input, and the key claims."""

import numpy as np
import pytest

from armlab.diagrams.delay import make_delay_diagram, simulate_experiment
from armlab.diagrams.robust_delay import RobustDelayConfig, make_robust_delay_diagram
from armlab.diagrams.robust_run import run_robust_case, simulate_built
from armlab.errors import ArmlabInputError


def test_seed_design_reproduces_the_seed_diagram():
    built = make_robust_delay_diagram(RobustDelayConfig(delay=0.5, design="seed",
                                                        model_error=0.05, noise=1e-4))
    run = simulate_built(built, 1.5)
    ref = simulate_experiment(make_delay_diagram(0.5, "rollout", model_error=0.05,
                                                 noise=1e-4), 1.5)
    np.testing.assert_allclose(run.x, ref.x, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(run.applied, ref.applied)


@pytest.mark.parametrize("steps", [1, 10])
def test_output_delay_feeds_the_controller_the_state_of_d_o_earlier(steps):
    from pydrake.systems.analysis import Simulator

    built = make_robust_delay_diagram(RobustDelayConfig(delay=0.2, output_delay=0.01 * steps,
                                                        correction="none"))
    sim = Simulator(built.diagram, built.initial_context())
    ctrl = built["controller"]
    used = []
    for k in range(40):  # mid-period: the update of t_k is done; "estimate" is what it read
        sim.AdvanceTo(0.01 * k + 0.005)
        used.append(ctrl.GetOutputPort("estimate").Eval(
            ctrl.GetMyContextFromRoot(sim.get_context())).copy())
    x = built.log("state", sim.get_context()).data().T
    assert np.abs(x[25, 7:]).max() > 1e-3  # the arm moves once the first torques arrive
    for k in range(steps, 40):
        np.testing.assert_allclose(used[k], x[k - steps], rtol=0, atol=1e-15)


@pytest.mark.parametrize("local_observer", [0.0, 200.0])
def test_the_initial_state_explains_the_held_payload(local_observer):
    """Item 5: the arm is held until t = D, and the controller (or the robot's observer)
    starts with the unexplained torque already attributed to the disturbance."""
    built = make_robust_delay_diagram(RobustDelayConfig(payload_kg=1.0,
                                                        local_observer=local_observer))
    root = built.initial_context()
    ctrl = built["controller"]
    dhat = ctrl.GetOutputPort("disturbance_estimate").Eval(ctrl.GetMyContextFromRoot(root))
    line = built.handles["initial_input"]
    if local_observer:
        obs = built["local_observer"]
        r = obs.GetOutputPort("residual").Eval(obs.GetMyContextFromRoot(root))
        q0 = built.handles["q0"]
        # the robot's observer explains the payload; the line and d^ hold nothing
        np.testing.assert_allclose(r, built.handles["robot_model"].gravity(q0)
                                   - built.handles["holding_torque"], atol=1e-12)
        np.testing.assert_allclose(line, 0.0, atol=1e-12)
        np.testing.assert_allclose(dhat, 0.0, atol=1e-12)
        assert abs(r[1]) > 6.0
    else:
        # the line holds the payload's holding torque; d^ is minus it (gravity pulls)
        np.testing.assert_allclose(dhat, -line, rtol=0, atol=1e-12)
        assert abs(dhat[1]) > 6.0  # 6.6 N m at S1 for 1 kg at the start pose
    run = simulate_built(built, 0.9)
    assert np.abs(run.x[:, :7] - built.handles["q0"]).max() < 1e-6  # held until t = D


@pytest.mark.parametrize("bad", [dict(design="best"), dict(robot_model_error=-1.0),
                                 dict(friction=(-0.1, 0.3)), dict(friction=(0.5,)),
                                 dict(output_delay=0.015), dict(quantize=-1e-3),
                                 dict(local_damping=-1.0), dict(correction="smith"),
                                 dict(initial_record="guess")])
def test_bad_configuration_is_one_clear_error(bad):
    with pytest.raises(ArmlabInputError):
        make_robust_delay_diagram(RobustDelayConfig(**bad))


def test_robust_design_with_exact_models_matches_the_delay_free_loop():
    """Target (c): exact models, D = 1 s, <= 2x the delay-free error (2.0e-3 rad)."""
    res, _, _ = run_robust_case(RobustDelayConfig())
    free = simulate_experiment(make_delay_diagram(0.0, "none"), 6.0)
    m = free.t >= 3.0 - 1e-9
    free_err = np.abs(free.q_des[m] - free.x[m, :7]).max()
    assert res["status"] == "ok"
    assert res["max_abs_error_rad"] <= 2.0 * free_err


def test_seed_design_breaks_at_two_percent_the_robust_design_does_not():
    seed, _, _ = run_robust_case(RobustDelayConfig(design="seed", model_error=0.02))
    robust, _, _ = run_robust_case(RobustDelayConfig(model_error=0.02))
    assert seed["status"] == "diverged" and seed["diverged_at_s"] < 2.5
    assert robust["status"] == "ok" and robust["max_abs_error_rad"] < 0.05


@pytest.mark.slow
@pytest.mark.parametrize("E, F, dh", [(0.2, 0.0, 1.0), (-0.2, 0.0, 1.0), (0.0, 0.0, 0.9),
                                      (0.0, 0.0, 1.1)])
def test_robust_design_holds_single_mismatches_with_noise(E, F, dh):
    res, _, _ = run_robust_case(RobustDelayConfig(model_error=E, robot_model_error=F,
                                                  assumed_delay=dh, noise=1e-3))
    assert res["status"] == "ok"
    assert res["max_abs_error_rad"] < 0.1


@pytest.mark.slow
def test_output_delay_exact_model_matches_the_delay_free_loop():
    """Target (d): D = D_o = 0.5 s, exact model, <= 2x the delay-free error."""
    res, _, _ = run_robust_case(RobustDelayConfig(delay=0.5, output_delay=0.5))
    free = simulate_experiment(make_delay_diagram(0.0, "none"), 6.0)
    m = free.t >= 3.0 - 1e-9
    assert res["status"] == "ok"
    assert res["max_abs_error_rad"] <= 2.0 * np.abs(free.q_des[m] - free.x[m, :7]).max()


@pytest.mark.slow
@pytest.mark.parametrize("E, F, m", [(0.2, -0.1, 1.0), (-0.2, 0.1, 0.0), (0.1, 0.1, 0.5)])
def test_robust_design_at_box_points_with_the_true_delay(E, F, m):
    """Box points at D^ = D, noise 1e-3, no friction: the robot's observer takes the
    payload and its own gravity error, the remote observer the rest (box study: 0.050,
    0.067, 0.003 rad; the bound here is the issue's 0.1 rad)."""
    res, _, _ = run_robust_case(RobustDelayConfig(model_error=E, robot_model_error=F,
                                                  payload_kg=m, noise=1e-3))
    assert res["status"] == "ok"
    assert res["max_abs_error_rad"] < 0.1
