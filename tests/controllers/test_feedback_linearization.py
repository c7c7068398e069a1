"""kappa (3.72): the fast RNEA form equals (3.60)/(3.72) as printed, and it makes the
error dynamics (3.73)-(3.75) exact on the 7-DOF model."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from armlab.controllers.feedback_linearization import (
    KappaLaw,
    TrackingGains,
    error_states,
    kappa_literal,
)
from armlab.errors import ArmlabInputError
from armlab.models.dynamics import ArmDynamics
from armlab.models.options import ModelOptions

DYN = ArmDynamics("right")
DYN_DAMPED = ArmDynamics("right", ModelOptions(damping=True))


def _state(seed):
    rng = np.random.default_rng(seed)
    q = rng.uniform(DYN.lower, DYN.upper)
    v = rng.uniform(-1.5, 1.5, 7)
    qd = q + rng.uniform(-0.3, 0.3, 7)
    vd = rng.uniform(-1, 1, 7)
    ad = rng.uniform(-2, 2, 7)
    gains = TrackingGains.of(rng.uniform(1, 30, 7), rng.uniform(1, 30, 7))
    return q, v, qd, vd, ad, gains


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), damped=st.booleans())
def test_fast_kappa_equals_literal_3_72(seed, damped):
    dyn = DYN_DAMPED if damped else DYN
    q, v, qd, vd, ad, gains = _state(seed)
    fast = KappaLaw(dyn, gains)(q, v, qd, vd, ad)
    literal = kappa_literal(dyn, gains, q, v, qd, vd, ad)
    np.testing.assert_allclose(fast, literal, rtol=1e-9, atol=1e-9)


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_closed_loop_error_dynamics_are_linear_3_73(seed):
    q, v, qd, vd, ad, gains = _state(seed)
    tau = KappaLaw(DYN, gains)(q, v, qd, vd, ad)
    qdd = DYN.forward_dynamics(q, v, tau)
    e1, e2 = error_states(q, v, qd, vd, gains.alpha)
    de1 = vd - v
    de2 = (ad - qdd) + gains.alpha * de1            # (3.57)
    np.testing.assert_allclose(de2, -gains.beta * e2, rtol=0, atol=1e-8)   # (3.73)
    np.testing.assert_allclose(de1, e2 - gains.alpha * e1, rtol=0, atol=1e-12)  # (3.74)


def test_kappa_holds_the_arm_at_rest_on_the_path():
    q = np.array([0.3, -0.5, 0.1, 0.9, -0.1, 1.2, 0.0])
    z = np.zeros(7)
    tau = KappaLaw(DYN, TrackingGains.of())(q, z, q, z, z)
    np.testing.assert_allclose(tau, DYN.gravity(q), rtol=0, atol=1e-10)


@pytest.mark.parametrize("alpha,beta", [(0, 1), (1, -2), (np.nan, 1), ([1, 2], 1)])
def test_bad_gains(alpha, beta):
    with pytest.raises(ArmlabInputError, match="alpha|beta"):
        TrackingGains.of(alpha, beta)


def test_gain_algebra():
    g = TrackingGains.of(3.0, 4.0)
    np.testing.assert_array_equal(g.kp, 12.0)
    np.testing.assert_array_equal(g.kd, 7.0)
