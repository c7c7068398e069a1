"""The desired trajectories (4.51)-(4.56): derivatives consistent, Assumption 6 bounds."""

import numpy as np
import pytest

from armlab.controllers.references import JointReference, constant, seed_tracking


@pytest.mark.parametrize("t", [0.3, 1.0, 2.5, 4.0, 7.3, 12.0, 19.0])
def test_tracking_derivatives_match_finite_differences(t):
    h = 1e-5
    f = np.array([seed_tracking(t + k * h) for k in (-1, 0, 1)])
    np.testing.assert_allclose((f[2, :2] - f[0, :2]) / (2 * h), f[1, 2:4], rtol=1e-6, atol=1e-8)
    np.testing.assert_allclose((f[2, 2:4] - f[0, 2:4]) / (2 * h), f[1, 4:6], rtol=1e-5, atol=1e-7)


def test_tracking_endpoints_and_bounds():
    q1, q2, *_ = seed_tracking(0.0)
    assert q1 == pytest.approx(np.pi / 2.5) and q2 == pytest.approx(-np.pi / 12)
    samples = np.array([seed_tracking(t) for t in np.linspace(0, 100, 2001)])
    assert np.all(np.isfinite(samples)) and np.abs(samples).max() < 2.0


def test_reference_system_outputs_the_function():
    ref = JointReference(constant([-1.0, 0.5]))
    ctx = ref.CreateDefaultContext()
    ctx.SetTime(3.0)
    np.testing.assert_array_equal(ref.GetOutputPort("desired").Eval(ctx), [-1, 0.5, 0, 0, 0, 0])
