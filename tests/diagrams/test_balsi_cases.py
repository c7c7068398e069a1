"""The seed's cases: the map from the seed's coordinates (4.50), the initial guess's
indefinite mass matrix, and the checks on every setting."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from armlab.diagrams.balsi_cases import SEED_THETA0, lumped_from_seed, make_case
from armlab.errors import ArmlabInputError
from armlab.models.two_link import mass_matrix_array
from armlab.verification.seed_regressor import seed_theta


def test_seed_values_map_onto_lumped_parameters():
    np.testing.assert_allclose(lumped_from_seed([3.34, 0.97, 1.44, 0.0]), [3.34, 0.97, 1.2, 0.0])
    np.testing.assert_allclose(lumped_from_seed(SEED_THETA0),
                               [2.338, 0.291, 0.8785358, 0.2276515], atol=1e-7)
    np.testing.assert_allclose(make_case("regulation").theta0, lumped_from_seed(SEED_THETA0))


@given(a3=st.floats(0.01, 5.0), a4=st.floats(-5.0, 5.0))
def test_map_inverts_4_50(a3, a4):
    th = np.array([3.0, 1.0, a3, a4])
    np.testing.assert_allclose(lumped_from_seed(seed_theta(th)), th, rtol=1e-9, atol=1e-9)


def test_initial_guess_mass_matrix_is_indefinite_where_it_matters():
    th0 = make_case("regulation").theta0
    for q2, sign in ((0.0, -1), (math.pi / 6, -1), (-0.29, -1), (0.80, -1), (1.5, 1), (-1.0, 1)):
        assert np.sign(np.linalg.det(mass_matrix_array([0.0, q2], th0))) == sign


def test_case_defaults_are_the_seeds():
    reg, trk = make_case("regulation"), make_case("tracking")
    assert reg.period == trk.period == 5.0
    np.testing.assert_allclose(np.diag(reg.P_V), [0.5, 0.5, 1.25, 1.25])
    np.testing.assert_allclose(np.diag(reg.P_a), [0.8] * 4)
    np.testing.assert_allclose(np.diag(trk.P_V), [0.5, 0.5, 0.25, 0.25])
    np.testing.assert_allclose(np.diag(trk.P_a), [0.5] * 4)
    assert reg.q0 == trk.q0 == (0.0, math.pi / 6) and reg.v0 == (-0.4, -0.1)


@pytest.mark.parametrize("change, match", [
    (dict(period=0.0), "T must be"), (dict(period=float("inf")), "T must be"),
    (dict(duration=-1.0), "duration"), (dict(theta0=(0.1, 0.3, 0.9, 0.2)), r"theta0\[0\]"),
    (dict(lower=(0, 0, 0)), "theta_lower must have 4"), (dict(V=(1.0, 0.0)), "V must be"),
    (dict(a=(-1.0, 1.0)), "a must be"), (dict(q0=(0.0,)), "q0 must have 2"),
    (dict(alpha=-1.0), "alpha"), (dict(law="sometimes"), "update law"),
])
def test_bad_settings(change, match):
    with pytest.raises(ArmlabInputError, match=match):
        make_case("regulation", **change)
    with pytest.raises(ArmlabInputError, match="unknown case"):
        make_case("hover")
