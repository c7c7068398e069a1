"""The seed's parametrization (4.47)-(4.50): exact only without gravity and with den at
the true parameters, so not a linear parametrization usable by an identifier."""

import numpy as np
import pytest

from armlab.models import two_link as tl
from armlab.verification.seed_regressor import residuals, seed_f_g, seed_theta


@pytest.fixture(scope="module")
def lumped():
    return tl.lumped_parameters(tl.make_two_link_plant())


def test_seed_theta_of_the_true_parameters(lumped):
    np.testing.assert_allclose(seed_theta(lumped.theta), [3.34, 0.97, 1.44, 0.0], atol=1e-14)


def test_identity_fails_with_gravity_holds_without(lumped):
    other = [2.338, 0.291, 0.8785358305951328, 0.2276515004112207]
    r = residuals(lumped.theta, lumped.gravity, samples=100, seed=1, a_inside=other)
    assert r["with_gravity"] > 1.0                      # missing -M^-1 G
    assert r["without_gravity"] < 1e-10 * r["scale"]    # an identity, given the true den
    assert r["without_gravity_den_at_other"] > 1.0      # not linear in theta


def test_gravity_residual_is_minus_minv_g(lumped):
    q, v, tau = np.array([0.4, -1.1]), np.array([0.3, -0.7]), np.array([2.0, -1.0])
    th = lumped.theta
    f34, g34 = seed_f_g(q, v, tau, th)
    qdd = tl.forward_dynamics(q, v, tau, th, lumped.gravity)
    M = tl.mass_matrix_array(q, th)
    G = np.array(tl.gravity_vector(q[0], q[1], lumped.gravity))
    np.testing.assert_allclose(f34 + g34 @ seed_theta(th) - qdd, np.linalg.solve(M, G),
                               rtol=1e-10, atol=1e-12)
