"""BaLSI internals: the incremental Z and G equal the double integrals (4.16)-(4.17),
re-centring changes nothing, trigger forms are checked."""

import numpy as np
import pytest

from armlab.controllers import balsi as bl
from armlab.errors import ArmlabInputError


def _brute_force(B, A, w):
    """Double sums over a quadrature grid: sum_t sum_s w_t w_s q^T q and q^T p."""
    dB = B[:, None] - B[None, :]          # (N, N, 2, 4)
    dA = A[:, None] - A[None, :]          # (N, N, 2)
    W2 = w[:, None] * w[None, :]
    G = np.einsum("ts,tsip,tsiq->pq", W2, dB, dB)
    Z = np.einsum("ts,tsip,tsi->p", W2, dB, dA)
    return G, Z


def _accumulate(acc, c, B, A, w):
    for Bk, Ak, wk in zip(B, A, w):
        Bc = Bk - c[:8].reshape(2, 4)
        Ac = Ak - c[8:]
        acc[bl._SB] += wk * Bc.ravel()
        acc[bl._SA] += wk * Ac
        acc[bl._SBB] += wk * (Bc.T @ Bc).ravel()
        acc[bl._SBA] += wk * Bc.T @ Ac
    return acc


@pytest.mark.parametrize("seed", [0, 1])
def test_incremental_gram_equals_double_integral_with_recentring(seed):
    rng = np.random.default_rng(seed)
    N = 120
    t = np.linspace(0.0, 3.0, N)
    w = np.full(N, t[1] - t[0])
    w[[0, -1]] *= 0.5                      # trapezoid weights
    B = 5.0 + np.sin(np.outer(t, rng.uniform(0.5, 3, 8)) + rng.uniform(0, 6, 8)).reshape(N, 2, 4)
    A = 40.0 + np.cos(np.outer(t, rng.uniform(0.5, 3, 2)))
    G_ref, Z_ref = _brute_force(B, A, w)
    # one pass with a fixed shift
    c = np.concatenate([B[0].ravel(), A[0]])
    acc = _accumulate(np.zeros(bl.N_ACC), c, B, A, w)
    G, Z = bl.gram_from_accumulators(acc, w.sum())
    np.testing.assert_allclose(G, G_ref, rtol=1e-11, atol=1e-11)
    np.testing.assert_allclose(Z, Z_ref, rtol=1e-11, atol=1e-11)
    # re-centre at two events on the way
    acc = np.zeros(bl.N_ACC)
    for lo, hi in ((0, 40), (40, 90), (90, N)):
        acc = _accumulate(acc, c, B[lo:hi], A[lo:hi], w[lo:hi])
        G_mid, Z_mid = bl.gram_from_accumulators(acc, w[:hi].sum())
        acc, c = bl.recenter(acc, c, w[:hi].sum())
        G_after, Z_after = bl.gram_from_accumulators(acc, w[:hi].sum())
        np.testing.assert_allclose(G_after, G_mid, rtol=1e-11, atol=1e-11)
        np.testing.assert_allclose(Z_after, Z_mid, rtol=1e-11, atol=1e-11)
        assert np.all(acc[bl._SB] == 0) and np.all(acc[bl._SA] == 0)
    np.testing.assert_allclose(G_after, G_ref, rtol=1e-11, atol=1e-11)
    np.testing.assert_allclose(Z_after, Z_ref, rtol=1e-11, atol=1e-11)
    assert np.linalg.eigvalsh(G_ref).min() > -1e-9   # PSD


def test_error_form():
    np.testing.assert_array_equal(bl.error_form("V", (1.0, 2.5), half=True),
                                  np.diag([0.5, 0.5, 1.25, 1.25]))
    np.testing.assert_array_equal(bl.error_form("a", (1, 2, 3, 4), half=False), np.diag([1, 2, 3, 4]))
    P = np.eye(4) + 0.1
    np.testing.assert_array_equal(bl.error_form("a", P.ravel(), half=False), P)
    for bad, match in (((1.0, -2.5), "positive definite"), ((1.0, 0.0), "positive definite"),
                       ((1.0, 2.0, 3.0), "2 weights"), ((1.0, np.nan), "finite"),
                       (np.triu(np.ones((4, 4))).ravel(), "symmetric")):
        with pytest.raises(ArmlabInputError, match=match):
            bl.error_form("V", bad, half=True)


def test_identifier_rejects_bad_input():
    args = dict(gravity=(24.5, 11.8), theta0=(2.3, 0.3, 0.9, 0.2), lower=(0.2, 0.03, 0, -9),
                upper=(25, 3, 9, 9), period=5.0, V=(1.0, 2.5), a=(0.8, 0.8))
    bl.BalsiIdentifier(**args)
    for change, match in ((dict(period=0.0), "T"), (dict(period=-1.0), "T"),
                          (dict(theta0=(30, 0.3, 0.9, 0.2)), r"theta0\[0\]"),
                          (dict(theta0=(2.3, 0.3, 0.9)), "theta0 must have 4"),
                          (dict(V=(1.0, -1.0)), "V must be positive definite"),
                          (dict(a=(0.0, 0.8)), "a must be positive definite")):
        with pytest.raises(ArmlabInputError, match=match):
            bl.BalsiIdentifier(**{**args, **change})
