"""The backstepping law (4.26)-(4.41): (4.39) holds with the true parameters; the
product form equals the seed's (4.41) wherever M(q, theta_hat) is invertible."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from armlab.controllers.backstepping import (
    backstepping_gains,
    backstepping_torque,
    gain_matrix,
)
from armlab.errors import ArmlabInputError
from armlab.models import two_link as tl

THETA = np.array([3.34, 0.97, 1.2, 0.0])
B = np.array([2.5 * 9.81, 1.2 * 9.81])
num = st.floats(-2.0, 2.0)


@settings(max_examples=60)
@given(q1=num, q2=num, v1=num, v2=num, d=st.lists(num, min_size=6, max_size=6),
       al=st.floats(0.2, 3.0), be=st.floats(0.2, 3.0))
def test_lyapunov_derivative_is_4_39(q1, q2, v1, v2, d, al, be):
    alpha = np.diag([al, 1.5 * al])
    beta = np.diag([be, 0.7 * be])
    K1, K2 = backstepping_gains(alpha, beta)
    x = np.array([q1, q2, v1, v2])
    d = np.array(d)
    tau = np.array(backstepping_torque(x, d, THETA, B, K1, K2))
    qdd = tl.forward_dynamics(x[:2], x[2:], tau, THETA, B)
    e1, e2 = x[:2] - d[:2], x[2:] - d[2:4]
    e2dot = qdd - d[4:]
    z = e2 + alpha @ e1
    zdot = e2dot + alpha @ e2
    vdot = e1 @ e2 + z @ zdot                               # V = |e1|^2/2 + |z|^2/2 (4.36)
    assert vdot == pytest.approx(-e1 @ alpha @ e1 - z @ beta @ z, rel=1e-9, abs=1e-9)


@settings(max_examples=40)
@given(q1=num, q2=st.floats(1.0, 2.5), v1=num, v2=num, d=st.lists(num, min_size=6, max_size=6))
def test_product_form_equals_seed_4_41(q1, q2, v1, v2, d):
    th = np.array([2.338, 0.291, 0.87854, 0.22765])        # M(q, th) invertible for q2 in [1, 2.5]
    x, d = np.array([q1, q2, v1, v2]), np.array(d)
    alpha, beta = np.eye(2), 2 * np.eye(2)
    K1, K2 = backstepping_gains(alpha, beta)
    M = tl.mass_matrix_array(x[:2], th)
    assert abs(np.linalg.det(M)) > 1e-3
    C = tl.coriolis_matrix(q2, v1, v2, th)
    G = np.array(tl.gravity_vector(q1, q2, B))
    e1, e2 = x[:2] - d[:2], x[2:] - d[2:4]
    z = e2 + alpha @ e1
    h = d[4:] + np.linalg.solve(M, C @ d[2:4] + G + C @ (z - alpha @ e1))       # (4.35)
    seed = M @ (h - (np.eye(2) + alpha @ beta) @ e1 - (alpha + beta) @ e2)   # (4.41)
    np.testing.assert_allclose(backstepping_torque(x, d, th, B, K1, K2), seed, rtol=1e-9, atol=1e-9)


def test_gain_checks():
    np.testing.assert_array_equal(gain_matrix("alpha", 2.0), 2 * np.eye(2))
    for bad in (0.0, -1.0, [[1, 2], [0, 1]], [[1, 0], [0, -1]], [1, 2, 3], math.nan):
        with pytest.raises(ArmlabInputError, match="alpha"):
            gain_matrix("alpha", bad)
