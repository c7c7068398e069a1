"""MomentumGram: the Welford recursion is the double integral (4.16)-(4.17)."""

import numpy as np
import pytest

from armlab.controllers.momentum_gram import MomentumGram
from armlab.errors import ArmlabInputError

N, P = 3, 4


def _signals(t):
    """Smooth test signals Phi (N x P), D (N x P), known (N) at time t."""
    k = np.arange(N * P).reshape(N, P)
    Phi = np.sin(0.7 * t + 0.3 * k) + 0.2 * k
    D = np.cos(1.3 * t - 0.1 * k) * (1 + 0.05 * k)
    known = np.array([np.sin(t), t * t, 1.0 + 0.5 * t])[:N]
    return Phi, D, known


def _run(quadrature, h, steps, taus):
    acc = MomentumGram(N, P, quadrature)
    x = acc.reset(*_signals(0.0))
    for j in range(steps):
        t0, t1 = j * h, (j + 1) * h
        mid = _signals(0.5 * (t0 + t1)) if quadrature == "simpson" else None
        acc.step(x, h, _signals(t1), taus[j], mid)
    return acc, x


def _reference(h, steps, taus, fine=400):
    """(G, Z) by brute force: A, B on a fine grid, double integral as a double sum."""
    ts, Bs, As = [], [], []
    J = np.zeros((N, P))
    A = np.zeros(N)
    sub = fine
    for j in range(steps):
        grid = np.linspace(j * h, (j + 1) * h, sub + 1)
        vals = [_signals(t) for t in grid]
        if j == 0:
            ts.append(grid[0]); Bs.append(vals[0][0] - J); As.append(A.copy())
        for a in range(sub):
            dt = grid[a + 1] - grid[a]
            # Simpson on each fine cell: exact enough (1e-13) for these smooth signals
            m = _signals(0.5 * (grid[a] + grid[a + 1]))
            J = J + dt / 6 * (vals[a][1] + 4 * m[1] + vals[a + 1][1])
            A = A + dt * taus[j] - dt / 6 * (vals[a][2] + 4 * m[2] + vals[a + 1][2])
            ts.append(grid[a + 1]); Bs.append(vals[a + 1][0] - J); As.append(A.copy())
    ts = np.array(ts)
    w = np.zeros(ts.size)
    w[:-1] += 0.5 * np.diff(ts)
    w[1:] += 0.5 * np.diff(ts)
    Bs, As = np.array(Bs), np.array(As)
    W = ts[-1] - ts[0]
    SB = np.einsum("k,kij->ij", w, Bs)
    SA = w @ As
    G = 2 * W * np.einsum("k,kij,kil->jl", w, Bs, Bs) - 2 * SB.T @ SB
    Z = 2 * W * np.einsum("k,kij,ki->j", w, Bs, As) - 2 * SB.T @ SA
    return G, Z, W


@pytest.mark.parametrize("quadrature,rtol", [("simpson", 1e-7), ("trapezoid", 5e-3)])
def test_welford_gram_is_the_double_integral(quadrature, rtol):
    h, steps = 0.05, 40
    taus = np.random.default_rng(0).standard_normal((steps, N))
    acc, x = _run(quadrature, h, steps, taus)
    G, Z, W = acc.gram(x)
    G_ref, Z_ref, W_ref = _reference(h, steps, taus)
    assert W == pytest.approx(W_ref, rel=1e-12)
    np.testing.assert_allclose(G, G_ref, rtol=0, atol=rtol * np.abs(G_ref).max())
    np.testing.assert_allclose(Z, Z_ref, rtol=0, atol=rtol * np.abs(Z_ref).max())


def test_simpson_converges_at_fourth_order():
    taus = np.random.default_rng(1).standard_normal((80, N))
    errs = []
    G_ref, _, _ = _reference(0.025, 80, taus)
    for h, steps in ((0.1, 20), (0.05, 40)):
        acc, x = _run("simpson", h, steps, taus[::int(round(h / 0.025))])
        errs.append(np.abs(acc.gram(x)[0] - _reference(h, steps, taus[::int(round(h / 0.025))])[0]).max())
    assert errs[1] < errs[0] / 8 or errs[1] < 1e-12 * np.abs(G_ref).max()


def test_exact_identity_gives_Z_equal_G_theta():
    """Data built to satisfy A(t) - A(s) = (B(t) - B(s)) theta give Z = G theta."""
    theta = np.array([0.5, -1.0, 2.0, 0.25])
    acc = MomentumGram(N, P, "simpson")
    # constant Phi, D and tau = known - D theta: B(t) = Phi - t D, A(t) = t (tau - known)
    Phi, D, known = _signals(0.3)
    tau = known - D @ theta
    x = acc.reset(Phi, D, known)
    for _ in range(25):
        acc.step(x, 0.01, (Phi, D, known), tau, (Phi, D, known))
    G, Z, _ = acc.gram(x)
    np.testing.assert_allclose(Z, G @ theta, rtol=0, atol=1e-12 * np.abs(Z).max())


def test_bad_quadrature_and_missing_midpoint():
    with pytest.raises(ArmlabInputError, match="quadrature"):
        MomentumGram(2, 2, "euler")
    acc = MomentumGram(N, P, "simpson")
    x = acc.reset(*_signals(0.0))
    with pytest.raises(ArmlabInputError, match="midpoint"):
        acc.step(x, 0.01, _signals(0.01), np.zeros(N))
