"""The least-distance forms of (4.20)/(4.22) against the Clarabel QPs they replace."""

import numpy as np
import pytest
from pydrake.solvers import MathematicalProgram, Solve

from armlab.controllers.balsi_ldp import FOUND, INFEASIBLE, LdpUpdater, least_distance
from armlab.controllers.balsi_update import LeastIncrementUpdater


def _problem(seed, p=20, spread=(-9, 3), noise=1e-7):
    rng = np.random.default_rng(seed)
    U, _ = np.linalg.qr(rng.standard_normal((p, p)))
    lam = 10.0 ** rng.uniform(*spread, p)
    G = U @ np.diag(lam) @ U.T
    true = rng.uniform(-1, 1, p)
    Z = G @ true + noise * rng.standard_normal(p)
    theta0 = rng.uniform(-1, 1, p)
    return G, Z, theta0, -1.1 * np.ones(p), 1.1 * np.ones(p)


def _cost(law, G, Z, th, th0, gamma):
    if law == "relaxed":
        return np.sum((th - th0) ** 2) + gamma * np.sum((Z - G @ th) ** 2)
    return np.sum((th - th0) ** 2)


@pytest.mark.parametrize("law", ["exact", "relaxed", "auto"])
@pytest.mark.parametrize("seed", range(6))
def test_ldp_matches_the_qp(law, seed):
    G, Z, th0, lo, hi = _problem(seed)
    kw = dict(gamma=1e6, law=law, rank_rtol=1e-7)
    a = LdpUpdater(lo, hi, **kw).update(G, Z, th0)
    b = LeastIncrementUpdater(lo, hi, **kw).update(G, Z, th0)
    assert a.law == b.law
    assert np.all(a.theta >= lo) and np.all(a.theta <= hi)
    # the same minimizer (the QP's interior-point tolerance is the looser of the two)
    np.testing.assert_allclose(a.theta, b.theta, rtol=0, atol=1e-6)
    form = "relaxed" if a.law == "4.22" else "exact"
    assert _cost(form, G, Z, a.theta, th0, 1e6) <= \
        _cost(form, G, Z, b.theta, th0, 1e6) * (1 + 1e-9) + 1e-12
    if a.law == "4.20":
        e, U = np.linalg.eigh(G)
        keep = e > 1e-7 * e[-1]
        np.testing.assert_allclose(U[:, keep].T @ a.theta, (U[:, keep].T @ Z) / e[keep],
                                   rtol=0, atol=1e-9)


def test_exact_data_give_the_exact_parameters():
    G, _, th0, lo, hi = _problem(3, spread=(-2, 2))
    true = np.linspace(-0.9, 0.9, G.shape[0])
    r = LdpUpdater(lo, hi, law="exact", rank_rtol=1e-9).update(G, G @ true, th0)
    assert r.law == "4.20" and r.rank == G.shape[0]
    np.testing.assert_allclose(r.theta, true, rtol=0, atol=1e-12)


def test_least_distance_proves_infeasibility_and_keeps_inside_points():
    lo, hi = np.zeros(2), np.ones(2)
    N = np.array([[0.0], [1.0]])
    # the line x0 = 2 misses the box
    assert least_distance(N, np.array([2.0, 0.5]), lo, hi)[0] == INFEASIBLE
    # a point inside is its own answer
    status, z = least_distance(N, np.array([0.5, 0.5]), lo, hi)
    assert status == FOUND and np.all(z == 0)
    # the line x0 + x1 = 1.5 through (1.5, 0): nearest point in the box on the line
    M = np.array([[-1.0], [1.0]]) / np.sqrt(2)
    status, z = least_distance(M, np.array([1.5, 0.0]), lo, hi)
    assert status == FOUND
    np.testing.assert_allclose(np.array([1.5, 0.0]) + M @ z, [1.0, 0.5], atol=1e-12)


@pytest.mark.parametrize("seed", range(4))
def test_polytope_form_matches_a_qp(seed):
    """With a transform T the box is on T th: compare with Drake's generic QP."""
    G, Z, th0, lo, hi = _problem(seed, p=8, spread=(-4, 2))
    rng = np.random.default_rng(100 + seed)
    T = np.eye(8) + 0.3 * rng.standard_normal((8, 8))
    r = LdpUpdater(lo, hi, law="exact", rank_rtol=1e-7, transform=T).update(G, Z, th0)
    e, U = np.linalg.eigh(G)
    keep = e > 1e-7 * e[-1]
    prog = MathematicalProgram()
    x = prog.NewContinuousVariables(8)
    prog.AddQuadraticErrorCost(np.eye(8), th0, x)
    prog.AddLinearEqualityConstraint(U[:, keep].T, (U[:, keep].T @ Z) / e[keep], x)
    prog.AddLinearConstraint(T, lo, hi, x)
    res = Solve(prog)
    if res.is_success():
        assert r.law == "4.20"
        np.testing.assert_allclose(r.theta, res.GetSolution(x), rtol=0, atol=1e-6)
        assert np.sum((r.theta - th0) ** 2) <= np.sum((res.GetSolution(x) - th0) ** 2) + 1e-9
    else:
        assert r.law != "4.20"


def test_infeasible_exact_set_falls_back_to_relaxed():
    G = np.diag([1.0, 1.0])
    Z = np.array([5.0, 0.5])            # exact solution (5, 0.5) is outside [0, 1]^2
    r = LdpUpdater(np.zeros(2), np.ones(2), gamma=1e6, law="auto").update(G, Z, np.zeros(2))
    assert r.law == "4.22" and "infeasible" in r.status
    np.testing.assert_allclose(r.theta, [1.0, 0.5], atol=1e-5)
