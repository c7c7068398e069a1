"""The shared scoring of tracking-error logs: synthetic logs with known answers, the
status rule, and what stopped a run (a controller blow-up vs a plant excursion)."""

import math

import numpy as np
import pytest

from armlab.diagrams.delay_config import DelayConfig
from armlab.simulation.simulate import SimulationOutcome
from armlab.scoring.tracking import (
    DEFAULT_OK_BOUND_RAD,
    error_at_stop,
    score_tracking,
    settling_time,
    stop_reason,
    tracking_status,
)
from armlab.experiments.delay_run import DelayRunConfig, run_delay

TS = 0.01


def decaying_log(t_end: float = 6.0, amp: float = 0.3, tau: float = 0.5):
    """Joint 0: held at 0.2 rad until t = 1, then amp exp(-(t - 1) / tau); joint 1:
    1e-3 sin(t). Sample times are k Ts (as Drake's logs)."""
    t = np.arange(int(round(t_end / TS)) + 1) * TS
    e0 = np.where(t < 1.0, 0.2, amp * np.exp(-(t - 1.0) / tau))
    return t, np.column_stack([e0, 1e-3 * np.sin(t)])


@pytest.mark.parametrize("amp,tau", [(0.3, 0.5), (0.05, 0.2), (0.5, 1.0)])
def test_decaying_error_has_the_known_tail_whole_and_settling(amp, tau):
    t, e = decaying_log(amp=amp, tau=tau)
    s = score_tracking(t, e, tail_start=4.0, whole_start=1.0, threshold=0.01)
    tail = t >= 4.0 - 1e-9
    expected_tail0 = amp * math.exp(-3.0 / tau)
    np.testing.assert_allclose(s["tail_max_abs_per_joint_rad"][0], expected_tail0, rtol=1e-12)
    np.testing.assert_allclose(s["tail_max_abs_per_joint_rad"][1], 1e-3 * np.abs(
        np.sin(t[tail])).max(), rtol=1e-12)
    np.testing.assert_allclose(s["whole_max_abs_rad"], max(amp, 1e-3), rtol=1e-12)
    assert s["tail_window_s"] == [pytest.approx(4.0, abs=1e-9), pytest.approx(6.0, abs=1e-9)]
    assert s["whole_window_s"][0] == pytest.approx(1.0, abs=1e-9)
    # the last sample with amp exp(-(t - 1) / tau) > 0.01: t < 1 + tau ln(amp / 0.01)
    crossing = 1.0 + tau * math.log(amp / 0.01)
    expected = np.floor(crossing / TS - 1e-9) * TS
    assert s["settling_time_s"] == pytest.approx(expected, abs=1e-9)
    assert s["settled"] and s["first_nonfinite_s"] is None
    rms = np.sqrt(np.mean(e[tail] ** 2))
    np.testing.assert_allclose(s["tail_rms_rad"], rms, rtol=1e-12)


def test_an_error_that_never_exceeds_the_threshold_settles_at_the_window_start():
    t, e = decaying_log(amp=0.005)
    e[t < 1.0] = 0.5  # the hold is outside the whole-run window
    assert settling_time(t, e, 0.01, start=1.0) == pytest.approx(1.0, abs=1e-9)


def test_a_run_stopped_before_the_tail_has_no_tail_but_a_whole_run_figure():
    t, e = decaying_log(t_end=2.5, amp=0.3)
    s = score_tracking(t, e, tail_start=4.0, whole_start=1.0)
    assert s["tail_max_abs_rad"] is None and s["tail_window_s"] is None
    assert s["tail_max_abs_per_joint_rad"] is None and s["tail_rms_rad"] is None
    assert s["whole_max_abs_rad"] == pytest.approx(0.3, rel=1e-12)


def test_an_empty_log_scores_nothing():
    s = score_tracking(np.zeros(0), np.zeros((0, 7)), tail_start=4.0, whole_start=1.0)
    assert all(s[k] is None for k in ("tail_max_abs_rad", "whole_max_abs_rad",
                                      "settling_time_s", "first_nonfinite_s"))
    assert s["settled"] is False
    assert error_at_stop(np.zeros((0, 7))) is None


def test_nan_samples_are_left_out_of_the_maxima_and_never_settle():
    t, e = decaying_log()
    blow = t >= 5.5 - 1e-9
    e[blow, 0] = np.nan
    s = score_tracking(t, e, tail_start=4.0, whole_start=1.0)
    assert s["first_nonfinite_s"] == pytest.approx(5.5, abs=1e-9)
    finite_tail = (t >= 4.0 - 1e-9) & ~blow
    np.testing.assert_allclose(s["tail_max_abs_rad"], np.abs(e[finite_tail]).max(), rtol=1e-12)
    assert s["settling_time_s"] == pytest.approx(6.0, abs=1e-9) and not s["settled"]
    assert error_at_stop(e) == pytest.approx(np.abs(e[~blow][-1]).max(), rel=1e-12)


@pytest.mark.parametrize("sim,tail,bound,status", [
    ("ok", 0.05, DEFAULT_OK_BOUND_RAD, "ok"),
    ("ok", 0.9, DEFAULT_OK_BOUND_RAD, "poor"),
    ("ok", 0.12, 0.2, "ok"),
    ("ok", 0.12, 0.1, "poor"),
    ("ok", None, DEFAULT_OK_BOUND_RAD, "poor"),
    ("ok", float("nan"), DEFAULT_OK_BOUND_RAD, "poor"),
    ("diverged", 0.01, DEFAULT_OK_BOUND_RAD, "diverged"),
])
def test_status_is_ok_only_when_the_tail_is_within_the_bound(sim, tail, bound, status):
    got, why = tracking_status(sim, tail, bound)
    assert got == status
    assert (why is not None) == (status == "poor")


@pytest.mark.parametrize("outcome,kind", [
    (SimulationOutcome("ok", 6.0), "time_limit"),
    (SimulationOutcome("diverged", 1.9, "x", watch="cmd", finite=False), "command_not_finite"),
    (SimulationOutcome("diverged", 1.9, "x", watch="cmd", finite=True),
     "command_out_of_bounds"),
    (SimulationOutcome("diverged", 1.9, "x", watch="plant state", finite=False),
     "plant_not_finite"),
    (SimulationOutcome("diverged", 1.9, "x", watch="joint speed", finite=True),
     "plant_left_bounds"),
    (SimulationOutcome("diverged", 1.9, "simulation failed: ..."), "integrator_failure"),
])
def test_stop_reason_kinds(outcome, kind):
    r = stop_reason(outcome, command_watches=("cmd",))
    assert r["kind"] == kind and r["t_s"] == outcome.t_end
    assert (r["bound"] == "joint speed") == (kind == "plant_left_bounds")


@pytest.mark.parametrize("case,kind", [
    # the seed's roll-out at +2 %: the commanded torque blows up while the arm is near
    # its path (the 1.96 s, 0.21 rad)
    (dict(delay=1.0, design="seed", model_error=0.02), "command_not_finite"),
    # no predictor beyond the delay margin: the arm itself swings off its path
    (dict(delay=0.2, predictor="none"), "plant_left_bounds"),
])
def test_stop_reason_tells_a_controller_blow_up_from_a_plant_excursion(case, kind):
    case = dict(case)
    r = run_delay(DelayRunConfig(DelayConfig.of(case.pop("delay"), **case), 2.5)).record
    s = r["stop_reason"]
    assert r["status"] == "diverged" and s["kind"] == kind
    assert s["t_s"] == pytest.approx(r["diverged_at_s"], abs=1e-12)
    if kind == "command_not_finite":
        assert s["plant_left_bounds_at_s"] is None
        assert 0.05 < s["plant_error_at_stop_rad"] < 0.5
    else:
        assert s["bound"] == "tracking error (rad)"
        assert s["plant_left_bounds_at_s"] == pytest.approx(s["t_s"], abs=0.011)
        assert s["plant_error_at_stop_rad"] > 1.0


def test_balsi_stop_reason_names_the_rate_bound_the_arm_left():
    """The two-link arm with a badly wrong fixed model spins up: the joint-rate watch
    (50 rad/s) stops it, a plant excursion, not a torque blow-up."""
    from armlab.diagrams.balsi_cases import lumped_from_seed, make_case
    from armlab.experiments.balsi_run import run_case

    bad = make_case("regulation", duration=5.0,
                    theta0=tuple(lumped_from_seed((0.2, 0.03, 2.0, 0.0))))
    s = run_case(bad, "none").summary
    r = s["stop_reason"]
    assert s["status"] == "diverged" and r["t_s"] == pytest.approx(s["t_end_s"])
    assert r["kind"] == "plant_left_bounds" and r["bound"] == "joint rate"
    assert r["plant_left_bounds_at_s"] == r["t_s"]
    assert s["tracking_error_last_2s_rad"] is None
    assert s["max_abs_angle_error_rad"] > 1.0
