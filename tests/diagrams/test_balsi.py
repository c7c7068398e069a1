"""The Chapter 4 experiments end to end: BaLSI identifies the arm exactly and regulates
or tracks; the trigger obeys (4.8)-(4.10); the baselines behave as stated."""

import math

import numpy as np
import pytest

from armlab.diagrams.balsi_cases import make_case
from armlab.experiments.balsi_run import run_case
from armlab.models.two_link import UPRIGHT

THETA = np.array([3.34, 0.97, 1.2, 0.0])


@pytest.fixture(scope="module", params=["regulation", "tracking"])
def balsi_run(request):
    case = make_case(request.param)
    return case, run_case(case, "balsi")


def test_balsi_identifies_and_converges(balsi_run):
    case, run = balsi_run
    s = run.summary
    assert s["status"] == "ok" and s["t_end_s"] == pytest.approx(case.duration)
    np.testing.assert_allclose(s["theta_true"], THETA, atol=1e-12)
    np.testing.assert_allclose(s["theta_hat_final"], THETA, atol=1e-5)
    assert 1 <= s["switches"] <= s["p"]                      # Theorem 7: at most p switches
    assert s["final_error_norm"] < 1e-5
    assert s["settle_time_s"] is not None and s["settle_time_s"] < 15.0
    assert s["trigger_reasons"][0] == "lyapunov"
    assert set(s["update_laws"]) == {"4.20"}


# The headline of the README: the exact law (4.20) identifies theta at the first,
# Lyapunov-triggered event (one switch), then the period T = 5 s triggers the rest.
HEADLINE = {"regulation": (1.745, 7.3), "tracking": (0.470, 6.3)}


def test_the_headline_one_switch_at_the_first_event(balsi_run):
    case, run = balsi_run
    s = run.summary
    first, settle = HEADLINE[case.name]
    assert s["switches"] == 1
    assert s["trigger_reasons"] == ["lyapunov", "period", "period", "period"]
    assert s["trigger_times_s"][0] == pytest.approx(first, abs=5e-4)
    assert np.diff(s["trigger_times_s"]) == pytest.approx([case.period] * 3, abs=1e-6)
    ev = run.events[0]
    np.testing.assert_allclose(ev.theta_after, THETA, atol=1e-5)  # identified at once
    assert s["settle_time_s"] == pytest.approx(settle, abs=0.05)


def test_identity_z_equals_g_theta_to_integration_error(balsi_run):
    """p(t, s) = q(t, s) theta is exact, so Z = G theta up to the integrator's error."""
    _, run = balsi_run
    for ev in run.events:
        G = np.array(ev.G).reshape(4, 4)
        Z = np.array(ev.Z)
        rel = np.max(np.abs(Z - G @ THETA)) / (np.max(np.abs(G)) * np.max(np.abs(THETA)))
        assert rel < 3e-7                                   # measured about 3e-8 at accuracy 1e-6
        assert np.linalg.eigvalsh(G).min() > 0              # excited in every direction


def test_trigger_obeys_4_8_to_4_10(balsi_run):
    case, run = balsi_run
    P_V, P_a = case.P_V, case.P_a
    E0 = run.state[0] - run.desired[0, :4]
    threshold = E0 @ P_V @ E0 + E0 @ P_a @ E0
    tau = 0.0
    for ev in run.events:
        if ev.reason == "period":
            assert ev.time - tau == pytest.approx(case.period, abs=1e-5)
        else:
            assert ev.time - tau < case.period
            assert ev.V == pytest.approx(threshold, rel=1e-4)      # (4.10) at r_i
        # between events V stays below the threshold and theta_hat is constant
        inside = (run.t > tau + 1e-9) & (run.t < ev.time - 1e-9)
        assert np.all(run.V[inside] <= threshold * (1 + 1e-6))
        th = run.theta_hat[inside]
        if th.size:
            np.testing.assert_array_equal(th, np.broadcast_to(ev.theta_before, th.shape))
        tau, threshold = ev.time, ev.threshold_next
    assert case.duration - tau < case.period


def test_update_is_recorded_with_its_cost(balsi_run):
    _, run = balsi_run
    for ev in run.events:
        assert ev.update_ms > 0 and ev.rank == 4 and ev.status == "ok"


@pytest.mark.parametrize("name", ["regulation", "tracking"])
def test_no_identifier_does_not_converge(name):
    s = run_case(make_case(name), "none").summary
    assert s["trigger_times_s"] == [] and s["switches"] is None
    np.testing.assert_allclose(s["theta_hat_final"], make_case(name).theta0)
    assert s["settle_time_s"] is None
    assert s["final_error_norm"] > 0.1 or s["status"] == "diverged"


def test_true_parameters_need_no_identifier():
    s = run_case(make_case("regulation", theta0=tuple(THETA)), "none").summary
    assert s["status"] == "ok" and s["final_error_norm"] < 1e-5


def test_unstable_baseline_ends_diverged_with_its_time():
    case = make_case("regulation", theta0=(0.2, 0.03, 2.0, 0.0))
    s = run_case(case, "none").summary
    assert s["status"] == "diverged" and s["t_end_s"] < case.duration
    assert "bound" in s["divergence_reason"]
    s = run_case(case, "balsi").summary                 # the same guess, with BaLSI
    assert s["status"] == "ok" and s["final_error_norm"] < 1e-5


def test_no_excitation_no_crash():
    """At rest on the target: G stays (nearly) zero, the period events must not crash."""
    case = make_case("regulation", q0=UPRIGHT, v0=(0.0, 0.0), duration=11.0)
    run = run_case(case, "balsi")
    assert run.summary["status"] == "ok" and run.summary["final_error_norm"] < 1e-9
    assert len(run.events) >= 1
    first = run.events[0]
    assert first.reason == "period" and first.rank == 0      # nothing excited yet
    np.testing.assert_allclose(first.theta_after, case.theta0, atol=1e-9)
    for ev in run.events:
        assert all(math.isfinite(x) for x in ev.theta_after)


def test_slotine_li_lyapunov_function_does_not_increase():
    case = make_case("tracking")
    run = run_case(case, "slotine-li", duration=8.0)
    # it runs its time; it does not track yet (0.69 rad over the last 2 s: "poor")
    assert run.summary["stop_reason"]["kind"] == "time_limit"
    assert run.summary["status"] == "poor"
    from armlab.models.two_link import mass_matrix_array

    lam = case.sl_lambda
    e = run.state[:, :2] - run.desired[:, :2]
    s = run.state[:, 2:] - run.desired[:, 2:4] + e @ lam.T
    tilde = run.theta_hat - THETA
    V = np.array([0.5 * s[k] @ mass_matrix_array(run.state[k, :2], THETA) @ s[k]
                  for k in range(len(run.t))]) + 0.5 * np.sum(tilde**2, axis=1) / case.sl_gamma
    assert np.max(np.diff(V)) < 1e-6 * V[0]
    assert V[-1] < 0.5 * V[0]


@pytest.mark.slow
@pytest.mark.parametrize("name", ["regulation", "tracking"])
def test_tighter_accuracy_tightens_the_identity(name):
    """At accuracy 1e-8 Z = G theta holds to ~3e-10 (README), and theta_hat to ~1e-9."""
    run = run_case(make_case(name, accuracy=1e-8), "balsi")
    for ev in run.events:
        G = np.array(ev.G).reshape(4, 4)
        rel = np.max(np.abs(np.array(ev.Z) - G @ THETA)) / (np.max(np.abs(G)) * np.max(THETA))
        assert rel < 3e-9
    np.testing.assert_allclose(run.summary["theta_hat_final"], THETA, atol=1e-7)
