"""The least-increment update laws (4.20) and (4.22) as QPs: exactness, singular and
ill-conditioned G, infeasibility fallback, bad input."""

import numpy as np
import pytest

from armlab.controllers.balsi_update import LeastIncrementUpdater, check_in_box
from armlab.errors import ArmlabInputError

LOWER = np.array([0.2, 0.03, 0.0, -9.0])
UPPER = np.array([25.0, 3.0, 9.0, 9.0])
THETA = np.array([3.34, 0.97, 1.2, 0.0])
THETA0 = np.array([2.338, 0.291, 0.87854, 0.22765])


def random_spd(rng, eig):
    Q, _ = np.linalg.qr(rng.normal(size=(4, 4)))
    return Q @ np.diag(eig) @ Q.T


@pytest.mark.parametrize("law", ["auto", "exact"])
def test_full_rank_g_gives_the_true_theta_in_one_step(law):
    G = random_spd(np.random.default_rng(0), [0.04, 1.1, 1.9, 4.2])
    res = LeastIncrementUpdater(LOWER, UPPER, law=law).update(G, G @ THETA, THETA0)
    assert res.law == "4.20" and res.rank == 4
    np.testing.assert_allclose(res.theta, THETA, atol=1e-7)


def test_relaxed_law_with_large_gamma_approaches_least_squares():
    G = random_spd(np.random.default_rng(1), [0.5, 1.0, 2.0, 3.0])
    res = LeastIncrementUpdater(LOWER, UPPER, gamma=1e8, law="relaxed").update(G, G @ THETA, THETA0)
    assert res.law == "4.22"
    np.testing.assert_allclose(res.theta, THETA, atol=1e-6)


@pytest.mark.parametrize("law", ["auto", "relaxed"])
def test_singular_g_moves_only_the_excited_directions(law):
    rng = np.random.default_rng(2)
    Q, _ = np.linalg.qr(rng.normal(size=(4, 4)))
    G = Q[:, :2] @ np.diag([1.0, 2.0]) @ Q[:, :2].T          # rank 2
    res = LeastIncrementUpdater(LOWER, UPPER, gamma=1e10, law=law).update(G, G @ THETA, THETA0)
    P = Q[:, :2] @ Q[:, :2].T                                # projector on range(G)
    expected = THETA0 + P @ (THETA - THETA0)                 # the least increment
    np.testing.assert_allclose(res.theta, expected, atol=1e-6)
    if law == "auto":
        assert res.rank == 2


@pytest.mark.parametrize("law", ["auto", "relaxed", "exact"])
def test_zero_g_holds_the_estimate(law):
    res = LeastIncrementUpdater(LOWER, UPPER, law=law).update(np.zeros((4, 4)), np.zeros(4), THETA0)
    np.testing.assert_allclose(res.theta, THETA0, atol=1e-8)


@pytest.mark.parametrize("law", ["auto", "relaxed", "exact"])
@pytest.mark.parametrize("cond", [1e8, 1e14, 1e20])
def test_ill_conditioned_g_does_not_crash(law, cond):
    rng = np.random.default_rng(3)
    G = random_spd(rng, [1.0 / cond, 1e-3, 1.0, 10.0])
    Z = G @ THETA + 1e-9 * rng.normal(size=4)                # slightly inconsistent data
    res = LeastIncrementUpdater(LOWER, UPPER, gamma=1e6, law=law).update(G, Z, THETA0)
    assert np.all(np.isfinite(res.theta))
    assert np.all(res.theta >= LOWER) and np.all(res.theta <= UPPER)
    # the two well-excited directions are identified in any case
    w, U = np.linalg.eigh(G)
    np.testing.assert_allclose(U[:, 2:].T @ res.theta, U[:, 2:].T @ THETA, atol=1e-4)


def test_round_off_level_excitation_is_ignored():
    G = 1e-32 * random_spd(np.random.default_rng(4), [1.0, 2.0, 3.0, 4.0])
    Z = G @ (THETA + 0.3)                      # meaningless data at round-off level
    up = LeastIncrementUpdater(LOWER, UPPER)
    held = up.update(G, Z, THETA0, window=5.0)
    assert held.law == "4.20" and held.rank == 0
    np.testing.assert_allclose(held.theta, THETA0, atol=1e-9)
    assert up.update(G, Z, THETA0).rank == 4   # without the window only the relative test


def test_solution_outside_theta_falls_back_to_relaxed_law():
    G = np.eye(4)
    outside = np.array([30.0, 0.97, 1.2, 0.0])               # a1 above its bound 25
    res = LeastIncrementUpdater(LOWER, UPPER, gamma=1e8, law="auto").update(G, G @ outside, THETA0)
    assert res.law == "4.22" and "Infeasible" in res.status
    assert res.theta[0] == pytest.approx(25.0, abs=1e-6)
    held = LeastIncrementUpdater(LOWER, UPPER, law="exact").update(G, G @ outside, THETA0)
    assert held.law == "hold"
    np.testing.assert_array_equal(held.theta, THETA0)


def test_non_finite_data_hold_the_estimate():
    G = np.eye(4)
    G[1, 1] = np.nan
    res = LeastIncrementUpdater(LOWER, UPPER).update(G, np.zeros(4), THETA0)
    assert res.law == "hold" and res.status == "non-finite data"
    np.testing.assert_array_equal(res.theta, THETA0)


def test_bad_inputs():
    with pytest.raises(ArmlabInputError, match="update law"):
        LeastIncrementUpdater(LOWER, UPPER, law="magic")
    with pytest.raises(ArmlabInputError, match="gamma"):
        LeastIncrementUpdater(LOWER, UPPER, gamma=0.0)
    with pytest.raises(ArmlabInputError, match=r"theta_lower\[1\]"):
        LeastIncrementUpdater([0, 5, 0, 0], [1, 1, 1, 1])
    with pytest.raises(ArmlabInputError, match="theta_upper must have 4 entries"):
        LeastIncrementUpdater(LOWER, [1, 2, 3])
    with pytest.raises(ArmlabInputError, match=r"theta0\[0\] = 30.0 is outside"):
        check_in_box("theta0", [30.0, 1, 1, 0], LOWER, UPPER)
    with pytest.raises(ArmlabInputError, match="G must be 4x4"):
        LeastIncrementUpdater(LOWER, UPPER).update(np.eye(3), np.zeros(3), THETA0)
