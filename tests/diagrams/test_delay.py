"""The delay diagram: exact delay timing, input history, divergence, predictors vs the
delay-free loop, robustness switches, determinism."""

import numpy as np
import pytest

from armlab.diagrams.delay import JointMeasurementNoise, make_delay_diagram
from armlab.diagrams.delay_config import DelayConfig, delay_steps
from armlab.simulation.delay import simulate_delay
from armlab.scoring.delay import metrics
from armlab.errors import ArmlabInputError
from armlab.experiments.delay_run import DelayRunConfig, check_duration
from armlab.experiments.delay_studies import equivalence_gap, run_case
from armlab.models.dynamics import ArmDynamics
from armlab.models.perturb import scale_link_masses


@pytest.fixture(scope="module")
def delay_free():
    result, run, _ = run_case(0.0, "none")
    return result, run


@pytest.mark.parametrize("delay", [0.0, 0.01, 0.05])
def test_applied_torque_is_the_command_exactly_n_periods_late(delay):
    exp = make_delay_diagram(DelayConfig.of(delay, "none"))
    run = simulate_delay(exp, 0.4)
    N = exp.config["delay_steps"]
    assert N == round(delay / 0.01)
    np.testing.assert_array_equal(run.applied[N:], run.commanded[:len(run.commanded) - N])
    np.testing.assert_array_equal(run.applied[:N],
                                  np.tile(exp.handles.holding_torque, (N, 1)))
    # the command of hold interval j is kappa of the state sampled at its start
    law = exp["controller"].law
    for j in (3, 17, 30):
        s = exp.handles.path.sample(run.t[j])
        x = run.x[j]
        np.testing.assert_allclose(law(x[:7], x[7:], s.q, s.v, s.a), run.commanded[j],
                                   rtol=0, atol=1e-12)


def test_holding_input_keeps_the_arm_still_until_the_first_torque_arrives():
    exp = make_delay_diagram(DelayConfig.of(0.5, "rollout"))
    run = simulate_delay(exp, 0.7)
    q0 = exp.handles.q0
    before = run.t <= 0.5 + 1e-9
    assert np.abs(run.x[before, :7] - q0).max() < 1e-9
    assert np.abs(run.x[before, 7:]).max() < 1e-9
    assert np.abs(run.x[~before, :7] - q0).max() > 1e-3  # and then it moves


def test_zero_input_history_drops_the_arm():
    exp = make_delay_diagram(DelayConfig.of(0.3, "rollout", initial_input="zero"))
    run = simulate_delay(exp, 0.3)
    np.testing.assert_array_equal(run.applied[:30], 0.0)
    assert np.abs(run.x[-1, :7] - exp.handles.q0).max() > 0.05


def test_holding_torque_includes_spring_and_payload():
    exp = make_delay_diagram(DelayConfig.of(0.0, "none"))
    dyn = ArmDynamics("right")
    hold = exp.handles.holding_torque
    np.testing.assert_allclose(hold, dyn.gravity(exp.handles.q0), rtol=0, atol=1e-9)
    heavy = make_delay_diagram(DelayConfig.of(0.0, "none", payload_kg=0.5))
    assert np.abs(heavy.handles.holding_torque - hold).max() > 1.0


def test_delay_free_loop_tracks(delay_free):
    result, run = delay_free
    assert result["status"] == "ok"
    assert result["max_abs_error_rad"] < 5e-3
    assert result["max_abs_error_whole_run_rad"] < 5e-3


@pytest.mark.parametrize("delay", [0.04])
def test_uncompensated_small_delay_tracks(delay):
    result, _, _ = run_case(delay, "none")
    assert result["status"] == "ok" and result["max_abs_error_rad"] < 0.05


def test_uncompensated_delay_past_the_margin_diverges_early():
    result, run, _ = run_case(0.2, "none")
    assert result["status"] == "diverged"
    assert result["diverged_at_s"] < 4.0 and result["divergence_reason"]
    assert result["max_abs_error_rad"] is None
    # the window [D + 3 s, end] was never reached, and the plant itself left its bounds
    assert result["error_window_s"] is None and result["error_window_reached"] is False
    assert result["plant_left_bounds_at_s"] is not None
    assert result["plant_left_bounds_at_s"] <= result["diverged_at_s"] + 1e-9
    assert np.all(np.isfinite(run.x))


@pytest.mark.parametrize("predictor", ["rollout", "integral"])
def test_predictor_at_one_second_meets_the_target(predictor, delay_free):
    result, run, _ = run_case(1.0, predictor)
    assert result["status"] == "ok"
    # the target: no more than twice the delay-free loop's figure
    assert result["max_abs_error_rad"] <= 2.0 * delay_free[0]["max_abs_error_rad"]
    # no computed torque before t = D; the torque peaks when the first one arrives
    assert result["peak_torque_time_s"] == pytest.approx(1.0)


def test_recursive_integral_is_numerically_unstable_where_the_rollout_is_not():
    """A finding: (3.8) evaluated recursively feeds its own past predictions back, and
    its quadrature error grows even with a perfect model and no noise (here at
    D = 0.3 s, towards the end of the run); the roll-out restarts from the measured
    state every period and does not."""
    integral, _, _ = run_case(0.3, "integral")
    rollout, _, _ = run_case(0.3, "rollout")
    assert rollout["max_abs_error_rad"] < 3e-3
    assert integral["max_abs_error_rad"] > 10 * rollout["max_abs_error_rad"]
    assert integral["max_prediction_error"]["q_rad"] > 100 * \
        rollout["max_prediction_error"]["q_rad"]
    # re-anchoring the window on a roll-out once per window (O(1) amortized) cures it
    fixed, _, _ = run_case(0.3, "integral", predictor_resync=30)
    assert fixed["max_abs_error_rad"] < 3e-3
    assert fixed["max_prediction_error"]["q_rad"] < 1e-6


def test_perfect_prediction_reproduces_the_delay_free_loop():
    """For t >= D the delayed loop is the delay-free loop from X(D), to within the
    predictor's integration error; the gap shrinks with the predictor's step."""
    coarse = equivalence_gap(0.5, "rollout", "heun2", 1)
    fine = equivalence_gap(0.5, "rollout", "heun2", 4)
    for g in (coarse, fine):
        assert g["status_delayed"] == "ok" and g["status_free"] == "ok"
        # the delay-free loop follows its sampled state: the gap is of the order of the
        # prediction error (tolerance: 3x it)
        assert g["gap_q_rad"] <= 3.0 * g["prediction_error"]["q_rad"] + 1e-9
    assert fine["gap_q_rad"] < coarse["gap_q_rad"] / 4  # second order: 16x in theory


@pytest.mark.parametrize("predictor,noise", [("rollout", 0.0), ("integral", 1e-4)])
def test_compiled_and_reference_predictors_give_the_same_closed_loop(predictor, noise):
    """The compiled kernels in the loop (default) against the NumPy/Pinocchio reference:
    the same run to the round-off of the ABA (observed: 1e-14 rad for the roll-out,
    2e-13 rad for the integral, whose recursion amplifies round-off; at D = 1 s over
    6 s, 6e-14 and 1e-10 rad)."""
    runs = [simulate_delay(make_delay_diagram(DelayConfig.of(0.5, predictor, noise=noise,
                                                          predictor_backend=b)), 2.0)
            for b in ("compiled", "python")]
    assert all(r.outcome.status == "ok" for r in runs)
    assert runs[0].x.shape == runs[1].x.shape
    np.testing.assert_allclose(runs[0].x, runs[1].x, rtol=0, atol=1e-10)
    np.testing.assert_allclose(runs[0].prediction, runs[1].prediction, rtol=0, atol=1e-10)


def test_noise_is_seeded_and_sample_held():
    a = make_delay_diagram(DelayConfig.of(0.2, "rollout", noise=1e-3, seed=4))
    b = make_delay_diagram(DelayConfig.of(0.2, "rollout", noise=1e-3, seed=4))
    c = make_delay_diagram(DelayConfig.of(0.2, "rollout", noise=1e-3, seed=5))
    ra, rb, rc = (simulate_delay(e, 0.5) for e in (a, b, c))
    assert ra.x.tobytes() == rb.x.tobytes()
    assert ra.x.tobytes() != rc.x.tobytes()
    sensor = JointMeasurementNoise(7, 1e-3, 0.01, seed=4)
    n1, n2 = sensor.angle_noise(3), sensor.angle_noise(3)
    np.testing.assert_array_equal(n1, n2)
    assert 0 < np.abs(n1).max() < 0.01


def test_model_error_scales_the_controllers_model_only():
    dyn = ArmDynamics("right")
    heavy = scale_link_masses(dyn, 1.1)
    q = np.array([0.3, -0.5, 0.1, 0.9, -0.1, 1.2, 0.0])
    np.testing.assert_allclose(heavy.mass_matrix(q), 1.1 * dyn.mass_matrix(q), rtol=1e-12,
                               atol=1e-14)
    np.testing.assert_allclose(heavy.gravity_links(q), 1.1 * dyn.gravity_links(q), rtol=1e-12,
                               atol=1e-12)
    np.testing.assert_allclose(heavy.spring_term(q), dyn.spring_term(q), rtol=0)
    exp = make_delay_diagram(DelayConfig.of(0.0, "none", model_error=0.1))
    assert exp["controller"].law.dyn.total_mass() == pytest.approx(1.1 * dyn.total_mass())
    np.testing.assert_allclose(exp.handles.holding_torque, dyn.gravity(exp.handles.q0),
                               atol=1e-9)  # the plant keeps the URDF's masses


BAD = [
    (dict(delay=-0.01), "delay"),
    (dict(delay=0.015), "0.015"),
    (dict(delay=0.1, predictor="magic"), "magic"),
    (dict(delay=0.1, predictor="rollout", model_error=-1.0), "-1.0"),
    (dict(delay=0.1, predictor="rollout", model_error=float("nan")), "nan"),
    (dict(delay=0.1, noise=-1e-3), "-0.001"),
    (dict(delay=0.1, payload_kg=-1), "-1"),
    (dict(delay=0.1, initial_input="sometimes"), "sometimes"),
    (dict(delay=0.1, predictor="rollout", assumed_delay=0.123), "0.123"),
    (dict(delay=0.1, predictor="rollout", assumed_delay=0.0), "assumed delay"),
]


@pytest.mark.parametrize("kwargs,named", BAD, ids=[str(k) for k, _ in BAD])
def test_bad_input(kwargs, named):
    kwargs = dict(kwargs)
    delay = kwargs.pop("delay")
    predictor = kwargs.pop("predictor", "none")
    with pytest.raises(ArmlabInputError, match=named.replace(".", r"\.").replace("-", r"\-")):
        DelayConfig.of(delay, predictor, **kwargs)


def test_delay_longer_than_the_path_is_rejected():
    class Path6:
        duration = 6.0

    with pytest.raises(ArmlabInputError, match="no computed torque"):
        check_duration(DelayRunConfig(DelayConfig.of(6.0), 8.0), Path6)
    with pytest.raises(ArmlabInputError, match="no computed torque"):
        check_duration(DelayRunConfig(DelayConfig.of(2.0), 2.0), Path6)
    assert delay_steps("delay", 0.3, 0.01) == 30


def test_metrics_of_a_short_run_have_no_window():
    """A run that ends before its tail window has tracked nothing that can be judged:
    not "ok" but "poor" (it ran its time), with its whole-run figures."""
    result, run, built = run_case(0.0, "none", duration=2.0)
    assert result["max_abs_error_rad"] is None and result["status"] == "poor"
    assert "tail window" in result["status_reason"]
    assert result["stop_reason"]["kind"] == "time_limit"
    assert result["error_window_reached"] is False
    assert metrics(run, built)["max_abs_error_whole_run_rad"] < 5e-3
    assert result["max_abs_error_since_arrival_rad"] < 5e-3


def test_the_diagram_has_one_shape_named_systems_and_exported_ports():
    built = make_delay_diagram(DelayConfig.of(0.2, "rollout", noise=1e-4))
    assert {"plant", "controller", "predictor", "delay", "sensor", "desired",
            "s1_spring"} <= set(built.systems)
    for name, system in built.systems.items():
        assert system.get_name() == name
    assert built.port_names()["outputs"] == ["state", "commanded_torque", "applied_torque",
                                             "predicted_state"]
    assert set(built.loggers) == {"state", "commanded_torque", "applied_torque",
                                  "prediction"}
    with pytest.raises(KeyError, match="identifier"):
        built["identifier"]


def test_a_resolved_arm_passed_down_builds_the_same_loop():
    """run_delay resolves the arm once and hands it to make_delay_diagram: the loop is
    the one built from the config alone; a path and an arm together are refused."""
    from armlab.diagrams.delay import resolve_arm

    cfg = DelayConfig.of(delay=0.3)
    arm = resolve_arm(cfg, None)
    a, b = make_delay_diagram(cfg), make_delay_diagram(cfg, arm=arm)
    assert a.config == b.config and b.handles.q0.tobytes() == a.handles.q0.tobytes()
    with pytest.raises(ArmlabInputError, match="not both"):
        make_delay_diagram(cfg, arm.path, arm=arm)
