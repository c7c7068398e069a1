"""The linearized sampled predictor loop: the issue's claims and its agreement with
simulation."""

import numpy as np
import pytest

from armlab.controllers.predictor_analysis import (
    LoopSpec,
    effective_damping,
    gravity_growth_rates,
    linearize,
    spectral_radius,
    steady_offset,
)
from armlab.paths.pick_place import PickPlacePath
from armlab.models.dynamics import ArmDynamics


@pytest.fixture(scope="module")
def lins():
    dyn, path = ArmDynamics("right"), PickPlacePath()
    return {t: linearize(dyn, path.q(t)) for t in (0.0, 3.0)}


def test_bare_arm_growth_rates_along_the_path():
    """The issue: ~1.4 1/s at the median point of the path, ~3.5 1/s at its worst."""
    dyn, path = ArmDynamics("right"), PickPlacePath()
    g = np.array([gravity_growth_rates(linearize(dyn, path.q(t))).max()
                  for t in np.linspace(0, 6, 61)])
    assert 1.3 < np.median(g) < 1.5
    assert 3.35 < g.max() < 3.55


def test_exact_model_predictor_loop_has_the_delay_free_poles(lins):
    """N = 5 periods, exact model, no mismatch: the radius is the slowest pole of the
    delay-free sampled error dynamics (or of the model's own modes), below 1, and the
    same for any N."""
    r5 = spectral_radius(lins[3.0], LoopSpec(delay_steps=5))
    r20 = spectral_radius(lins[3.0], LoopSpec(delay_steps=20))
    assert r5 < 1.0
    assert r20 == pytest.approx(r5, abs=1e-6)
    # exact model: the loop holds q* (its constant term is the holding torque G(q*))
    np.testing.assert_allclose(steady_offset(lins[3.0], LoopSpec(delay_steps=5)), 0.0,
                               atol=1e-9)


@pytest.mark.parametrize("E, stable", [(0.01, True), (0.02, False), (-0.02, False)])
def test_seed_loop_at_mid_path_breaks_between_one_and_two_percent(lins, E, stable):
    rho = spectral_radius(lins[3.0], LoopSpec(model_error=E))
    assert (rho < 1.0) == stable


def test_a_one_percent_error_leaves_a_quarter_radian_offset_at_mid_path(lins):
    """Stable, but the bias E G, integrated by the unstable model over D, moves the
    equilibrium by ~0.28 rad: far outside any linearization (the sim diverges)."""
    off = np.abs(steady_offset(lins[3.0], LoopSpec(model_error=0.01))).max()
    assert 0.2 < off < 0.4
    off0 = np.abs(steady_offset(lins[0.0], LoopSpec(model_error=0.01))).max()
    assert off0 < 0.1  # at the start the arm is close to upright-stable


def test_local_gravity_compensation_and_observer_turn_the_bias_into_no_offset(lins):
    lin = lins[3.0]
    spec = LoopSpec(local_gravity=True, local_damping=effective_damping(lins[0.0], 20.0),
                    local_observer=200.0, correction="observer", alpha=3.0, beta=3.0,
                    observer_rate=15.0, disturbance_rate=1.0, robot_model_error=0.1,
                    model_error=-0.2)
    assert spectral_radius(lin, spec) < 1.0
    assert np.abs(steady_offset(lin, spec)).max() < 1e-6


@pytest.mark.slow
@pytest.mark.parametrize("kw", [dict(), dict(model_error=0.2), dict(assumed_delay=0.9)])
def test_linear_analysis_matches_the_simulated_step_response_at_rest(kw):
    from armlab.diagrams.delay_config import DelayConfig
    from armlab.experiments.robust_delay import static_check

    r = static_check(3.0, DelayConfig.of(1.0, design="robust", **kw))
    np.testing.assert_allclose(r["sim_envelope_rad"], r["linear_envelope_rad"], rtol=0.1,
                               atol=2e-4)


def test_a_spectral_radius_does_not_depend_on_what_was_computed_before(lins):
    """The sparse eigensolver starts from a seeded vector, not from state left by the
    previous call."""
    spec = LoopSpec(model_error=0.1)
    first = spectral_radius(lins[3.0], spec)
    spectral_radius(lins[0.0], LoopSpec(model_error=-0.2, delay_steps=20))
    assert spectral_radius(lins[3.0], spec) == first
