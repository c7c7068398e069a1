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


def _batch(seed, sigma, nodes=40, n=3, p=12):
    """Node data of the momentum identity, ``A_i = B_i th + noise``, and the sums the
    identifier forms from them (armlab.controllers.momentum_gram, equal weights)."""
    rng = np.random.default_rng(seed)
    B = rng.standard_normal((nodes, n, p)) * 10.0 ** -np.linspace(0, 4, p)
    true = rng.uniform(-0.5, 0.5, p)
    A = B @ true + sigma * rng.standard_normal((nodes, n))
    W = 1.0
    dB, dA = B - B.mean(axis=0), A - A.mean(axis=0)
    G = 2 * W * np.einsum("kij,kil->jl", dB, dB) / nodes
    Z = 2 * W * np.einsum("kij,ki->j", dB, dA) / nodes
    S = 2 * W * np.sum(dA * dA) / nodes
    return G, Z, S, W, n * (nodes - 1), true


@pytest.mark.parametrize("seed", range(6))
def test_gate_uses_only_directions_the_noise_cannot_spoil(seed):
    """Noisy data: the plain rule resolves every direction and spoils the weak ones;
    the gate uses a direction only when the batch's own residual bounds its error
    within Theta's extent along it, and holds the rest."""
    G, Z, S, W, m, true = _batch(seed, sigma=1e-3)
    p = true.size
    th0 = true + np.random.default_rng(50 + seed).uniform(-0.3, 0.3, p)
    box = dict(lower=-2 * np.ones(p), upper=2 * np.ones(p), law="exact", rank_rtol=1e-12)
    plain = LdpUpdater(**box).update(G, Z, th0, window=W)
    gated = LdpUpdater(**box, gate="residual").update(G, Z, th0, window=W, S=S, equations=m)
    _, U = np.linalg.eigh(G)
    before = np.abs(U.T @ (th0 - true))
    assert plain.rank == p and 0 < gated.rank < p
    assert np.linalg.norm(gated.theta - true) < np.linalg.norm(plain.theta - true)
    # the gate's bound holds: along the directions used the error is within eps_k
    lam = np.linalg.eigvalsh(G)
    used = np.argsort(lam)[::-1][:gated.rank]
    R = (S - np.sum((U.T @ Z) ** 2 / lam)) / (2 * W) * m / (m - p)
    eps = np.sqrt(2 * W * max(R, 0.0) / lam)
    assert np.all(np.abs(U.T @ (gated.theta - true))[used] <= eps[used])
    assert np.any(np.abs(U.T @ (plain.theta - true)) > before)
    assert gated.status == f"gated: {gated.rank}/{p} directions"


def test_gate_gives_no_estimate_from_a_batch_without_spare_equations():
    G, Z, S, W, _, true = _batch(0, sigma=0.0)
    p = true.size
    up = LdpUpdater(-2 * np.ones(p), 2 * np.ones(p), law="exact", rank_rtol=1e-12,
                    gate="residual")
    th0 = np.zeros(p)
    held = up.update(G, Z, th0, window=W, S=S, equations=p)
    assert held.rank == 0 and held.status == f"gated: {p} equations for {p} directions"
    np.testing.assert_array_equal(held.theta, th0)
    # exact data with spare equations: the gate is (4.20)
    full = up.update(G, Z, th0, window=W, S=S, equations=3 * 39)
    assert full.rank == p
    np.testing.assert_allclose(full.theta, true, rtol=0, atol=1e-9)


def _excited_batch(seed, p=8, m=60, excited=8, noise=1e-4, W=1.0):
    """A synthetic batch (G, Z, S) of ``m`` equations ``a_i = x_i th_true + e_i`` whose
    rows excite only the first ``excited`` of ``p`` random directions, in the form
    the gate reads (armlab.controllers.momentum_gram: ``G = 2W sum w_i (x_i - m_x)^T
    (x_i - m_x)`` with weights ``w_i = 1 / m``)."""
    rng = np.random.default_rng(seed)
    Q, _ = np.linalg.qr(rng.standard_normal((p, p)))
    X = rng.standard_normal((m, excited)) @ Q[:, :excited].T
    true = rng.uniform(-1, 1, p)
    a = X @ true + noise * rng.standard_normal(m)
    Xc, ac = X - X.mean(axis=0), a - a.mean()
    G, Z, S = 2 * W * Xc.T @ Xc / m, 2 * W * Xc.T @ ac / m, 2 * W * ac @ ac / m
    return G, Z, S, true, rng


@pytest.mark.parametrize("excited,m", [(8, 60), (5, 60), (8, 6)])
@pytest.mark.parametrize("seed", range(4))
def test_torque_bound_contains_the_true_error(seed, excited, m):
    """The identifier's own bound on its torque error (from the batch and the box only)
    is at least the true error on regressor rows it was not fitted on; from a fully
    excited batch it is also small (the test fails on an unsound or on a trivial
    bound)."""
    from armlab.controllers.balsi_ldp import torque_bound

    p = 8
    G, Z, S, true, rng = _excited_batch(seed, p=p, m=m, excited=excited)
    lo, hi = -1.2 * np.ones(p), 1.2 * np.ones(p)
    up = LdpUpdater(lo, hi, law="auto", rank_rtol=1e-7, gate="residual")
    th = up.update(G, Z, np.zeros(p), window=1.0, S=S, equations=m - 1).theta
    Y = rng.standard_normal((200, p))                 # held-out rows, all directions
    bound, predicted = torque_bound(Y, up.uncertainty, th)
    true_err = float(np.sqrt(np.mean((Y @ (th - true)) ** 2)))
    np.testing.assert_allclose(predicted, np.sqrt(np.mean((Y @ th) ** 2)), rtol=1e-12)
    assert bound >= true_err
    if excited == p and m > p:
        assert bound <= 1e-2 * predicted


def test_torque_bound_is_off_without_the_gate():
    G, Z, S, _, _ = _excited_batch(0)
    up = LdpUpdater(-2 * np.ones(8), 2 * np.ones(8), gate="none")
    up.update(G, Z, np.zeros(8), window=1.0, S=S, equations=60)
    assert up.uncertainty is None
