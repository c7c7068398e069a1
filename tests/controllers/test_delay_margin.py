"""Linearized delay margin of kappa (3.72): closed form, sampled model, predictor loop."""

import math

import numpy as np
import pytest

from armlab.controllers.delay_margin import (
    continuous_delay_margin,
    delay_margin_report,
    gravity_stiffness_eigenvalues,
    predictor_loop_radius,
    sampled_delay_steps,
    sampled_spectral_radius,
)
from armlab.models.dynamics import ArmDynamics


@pytest.mark.parametrize("alpha,beta", [(5, 5), (2, 10), (30, 30)])
def test_double_integrator_closed_form(alpha, beta):
    kp, kd = alpha * beta, alpha + beta
    wc = math.sqrt((kd ** 2 + math.sqrt(kd ** 4 + 4 * kp ** 2)) / 2)
    assert continuous_delay_margin(kp, kd) == pytest.approx(math.atan(kd * wc / kp) / wc,
                                                            rel=1e-12)


@pytest.mark.parametrize("lam", [-10.0, 0.0, 40.0, 140.0])
def test_root_is_on_the_imaginary_axis_at_the_margin(lam):
    kp, kd = 25.0, 10.0
    d = continuous_delay_margin(kp, kd, lam)
    # s^2 + lam (1 - e^{-sD}) + (kd s + kp) e^{-sD} = 0 has a root s = j w
    b, c = -(2 * lam + kd * kd), lam * lam - (kp - lam) ** 2
    ws = [math.sqrt(w2) for w2 in ((-b + math.sqrt(b * b - 4 * c)) / 2,
                                    (-b - math.sqrt(b * b - 4 * c)) / 2) if w2 > 0]
    res = [abs(-(w * w) + lam * (1 - np.exp(-1j * w * d)) + (kd * 1j * w + kp)
               * np.exp(-1j * w * d)) for w in ws]
    assert min(res) < 1e-9


def test_sampled_margin_tends_to_the_continuous_one_minus_half_a_period():
    kp, kd = 25.0, 10.0
    cont = continuous_delay_margin(kp, kd)
    for ts in (1e-2, 2e-3):
        n = sampled_delay_steps(kp, kd, 0.0, ts)
        assert cont - ts / 2 - ts <= n * ts <= cont - ts / 2 + ts


def test_spectral_radius_crosses_one_at_the_sampled_margin():
    n = sampled_delay_steps(25.0, 10.0, 0.0, 0.01)
    assert sampled_spectral_radius(25.0, 10.0, 0.0, 0.01, n) < 1.0
    assert sampled_spectral_radius(25.0, 10.0, 0.0, 0.01, n + 1) >= 1.0
    # no delay: the poles of the sampled loop, near exp(-5 Ts) (double pole at -5)
    assert sampled_spectral_radius(25.0, 10.0, 0.0, 0.01, 0) == pytest.approx(
        math.exp(-0.05), abs=0.01)


def test_margin_shrinks_with_gain():
    margins = [delay_margin_report(w, w, 0.01, [0.0])["sampled_margin_s"] for w in (3, 5, 10, 30)]
    assert margins == sorted(margins, reverse=True)
    # the seed's finding (0.01 s stable, 0.02 s not) corresponds to alpha = beta ~ 30
    assert delay_margin_report(30, 30, 0.01, [0.0])["first_unstable_delay_s"] == \
        pytest.approx(0.02)


def test_perfect_predictor_restores_the_delay_free_poles():
    free = sampled_spectral_radius(25.0, 10.0, 40.0, 0.01, 0)
    assert predictor_loop_radius(25.0, 10.0, 0.01, 50, 50, 40.0) == pytest.approx(free,
                                                                                  abs=1e-6)
    assert predictor_loop_radius(25.0, 10.0, 0.01, 100, 90, 0.0) > 1.0  # 10 % mismatch


def test_gravity_stiffness_is_real_and_matches_finite_differences():
    dyn = ArmDynamics("right")
    q = np.array([0.3, -0.5, 0.1, 0.9, -0.1, 1.2, 0.0])
    lam = gravity_stiffness_eigenvalues(dyn, q)
    h = 1e-6
    dG = np.array([(dyn.gravity(q + h * e) - dyn.gravity(q - h * e)) / (2 * h)
                   for e in np.eye(7)]).T
    ev = np.sort(np.linalg.eigvals(np.linalg.solve(dyn.mass_matrix(q), dG)).real)
    np.testing.assert_allclose(lam, ev, rtol=1e-5, atol=1e-5)
