"""The designs of the delayed loop (issue 11): presets are switches, timing of the
output delay, the initial-line convention, bad input, and the key claims."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from armlab.diagrams.delay import make_delay_diagram
from armlab.diagrams.delay_config import SEED, DelayConfig
from armlab.simulation.delay import simulate_delay
from armlab.scoring.delay import window_error
from armlab.errors import ArmlabInputError
from armlab.experiments.delay_run import DelayRunConfig, run_delay


def _record(**kw):
    return run_delay(DelayRunConfig(DelayConfig.of(kw.pop("delay", 1.0), **kw))).record


@pytest.fixture(scope="module")
def delay_free_error():
    """max |e| of the loop without delay over a window [start, end] (the yardstick of
    targets (c) and (d), taken over the delayed run's own window)."""
    run = run_delay(DelayRunConfig(DelayConfig.of(0.0, "none"))).run
    return lambda start: window_error(run, start)


def test_a_design_is_only_its_switches():
    """The robust design with every switch set to the seed's is the seed design."""
    kw = dict(delay=0.5, model_error=0.05, noise=1e-4)
    seed = simulate_delay(make_delay_diagram(DelayConfig.of(design="seed", **kw)), 1.5)
    as_seed = simulate_delay(make_delay_diagram(DelayConfig.of(design="robust", **SEED, **kw)),
                             1.5)
    np.testing.assert_array_equal(as_seed.x, seed.x)
    np.testing.assert_array_equal(as_seed.applied, seed.applied)


@pytest.mark.parametrize("steps", [1, 10])
def test_output_delay_feeds_the_predictor_the_state_of_d_o_earlier(steps):
    built = make_delay_diagram(DelayConfig.of(0.2, design="robust", output_delay=0.01 * steps,
                                           correction="none"))
    sim = Simulator(built.diagram, built.initial_context())
    pred = built["predictor"]
    used = []
    for k in range(40):
        # at t_k before its update (the simulator stops there): the step the update of
        # t_k applies, from the measurement it reads
        sim.AdvanceTo(0.01 * k)
        used.append(pred.GetOutputPort("estimate").Eval(
            pred.GetMyContextFromRoot(sim.get_context())).copy())
    x = built.log("state", sim.get_context()).data().T
    assert np.abs(x[25, 7:]).max() > 1e-3  # the arm moves once the first torques arrive
    for k in range(steps, 40):
        np.testing.assert_allclose(used[k], x[k - steps], rtol=0, atol=1e-15)


@pytest.mark.parametrize("local_observer", [0.0, 200.0])
def test_the_initial_state_explains_the_held_payload(local_observer):
    """The arm is held until t = D, and the remote observer (or the robot's) starts with
    the unexplained torque already attributed to the disturbance."""
    built = make_delay_diagram(DelayConfig.of(1.0, design="robust", payload_kg=1.0,
                                           local_observer=local_observer))
    root = built.initial_context()
    pred = built["predictor"]
    dhat = pred.GetOutputPort("disturbance_estimate").Eval(pred.GetMyContextFromRoot(root))
    line = built.handles.initial_input
    if local_observer:
        obs = built["local_observer"]
        r = obs.GetOutputPort("residual").Eval(obs.GetMyContextFromRoot(root))
        q0 = built.handles.q0
        # the robot's observer explains the payload; the line and d^ hold nothing
        np.testing.assert_allclose(r, built.handles.robot_model.gravity(q0)
                                   - built.handles.holding_torque, atol=1e-12)
        np.testing.assert_allclose(line, 0.0, atol=1e-12)
        np.testing.assert_allclose(dhat, 0.0, atol=1e-12)
        assert abs(r[1]) > 6.0
    else:
        # the line holds the payload's holding torque; d^ is minus it (gravity pulls)
        np.testing.assert_allclose(dhat, -line, rtol=0, atol=1e-12)
        assert abs(dhat[1]) > 6.0  # 6.6 N m at S1 for 1 kg at the start pose
    run = simulate_delay(built, 0.9)
    assert np.abs(run.x[:, :7] - built.handles.q0).max() < 1e-6  # held until t = D


@pytest.mark.parametrize("bad, names", [
    (dict(design="best"), "best"), (dict(robot_model_error=-1.0), "-1.0"),
    (dict(friction=(-0.1, 0.3)), "-0.1"), (dict(friction=(0.5,)), "(0.5,)"),
    (dict(output_delay=0.015), "0.015"), (dict(quantize=-1e-3), "-0.001"),
    (dict(local_damping=-1.0), "-1.0"), (dict(correction="smith"), "smith"),
    (dict(initial_record="guess"), "guess"), (dict(payload_kg=50.0), "50.0"),
    (dict(design="robust", predictor="integral"), "integral"),
    (dict(local_observer=100.0, local_gravity=False), "local-gravity"),
    (dict(design="impedance", delay=0.0, predictor="none"), "impedance")])
def test_bad_configuration_is_one_clear_error(bad, names):
    kw = dict(delay=1.0)
    kw.update(bad)
    with pytest.raises(ArmlabInputError, match=names.replace("(", r"\(").replace(")", r"\)")):
        DelayConfig.of(kw.pop("delay"), **kw)


def test_robust_design_with_exact_models_matches_the_delay_free_loop(delay_free_error):
    """Target (c): exact models, D = 1 s, <= 1.3x the delay-free error over the SAME
    window [D + 3 s, end] (measured 1.26x)."""
    res = _record(design="robust")
    assert res["status"] == "ok"
    start = res["error_window_s"][0]
    assert start == pytest.approx(4.0, abs=1e-9)
    assert res["max_abs_error_rad"] <= 1.3 * delay_free_error(start)


def test_seed_design_breaks_at_two_percent_the_robust_design_does_not():
    seed = _record(design="seed", model_error=0.02)
    robust = _record(design="robust", model_error=0.02)
    assert seed["status"] == "diverged" and seed["diverged_at_s"] < 2.5
    assert robust["status"] == "ok" and robust["max_abs_error_rad"] < 0.05


def test_impedance_baseline_runs_without_a_torque_controller():
    res = _record(design="impedance", model_error=0.2)
    assert res["status"] == "ok" and res["max_abs_error_rad"] < 0.1
    assert res["predictor_scheme"] is None and res["gains"] is None


@pytest.mark.slow
@pytest.mark.parametrize("E, F, dh", [(0.2, 0.0, 1.0), (-0.2, 0.0, 1.0), (0.0, 0.0, 0.9),
                                      (0.0, 0.0, 1.1)])
def test_robust_design_holds_single_mismatches_with_noise(E, F, dh):
    res = _record(design="robust", model_error=E, robot_model_error=F, assumed_delay=dh,
                  noise=1e-3)
    assert res["status"] == "ok"
    assert res["max_abs_error_rad"] < 0.1


@pytest.mark.slow
def test_output_delay_exact_model_matches_the_delay_free_loop(delay_free_error):
    """Target (d): D = D_o = 0.5 s, exact model, <= 2x the delay-free error over the
    same window (measured 1.27x)."""
    res = _record(delay=0.5, design="robust", output_delay=0.5)
    assert res["status"] == "ok"
    assert res["max_abs_error_rad"] <= 2.0 * delay_free_error(res["error_window_s"][0])


@pytest.mark.slow
@pytest.mark.parametrize("E, F, m", [(0.2, -0.1, 1.0), (-0.2, 0.1, 0.0), (0.1, 0.1, 0.5)])
def test_robust_design_at_box_points_with_the_true_delay(E, F, m):
    """Box points at D^ = D, noise 1e-3, no friction: the robot's observer takes the
    payload and its own gravity error, the remote observer the rest (the bound here is
    the issue's 0.1 rad)."""
    res = _record(design="robust", model_error=E, robot_model_error=F, payload_kg=m,
                  noise=1e-3)
    assert res["status"] == "ok"
    assert res["max_abs_error_rad"] < 0.1
