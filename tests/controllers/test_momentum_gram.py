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


def _integrals(t, h, taus):
    """Exact int_0^t D and int_0^t (tau - known) for the signals above."""
    k = np.arange(N * P).reshape(N, P)
    J = (np.sin(1.3 * t - 0.1 * k) - np.sin(-0.1 * k)) / 1.3 * (1 + 0.05 * k)
    known = np.array([1.0 - np.cos(t), t ** 3 / 3.0, t + 0.25 * t * t])[:N]
    j = min(int(np.floor(t / h + 1e-12)), len(taus) - 1)
    torque = h * np.sum(taus[:j], axis=0) + (t - j * h) * taus[j]
    return J, torque - known


def _reference(h, steps, taus, fine=40):
    """(G, Z) with exact inner integrals and composite Simpson (fine grid) outside."""
    T = h * steps
    ts = np.linspace(0.0, T, 2 * fine * steps + 1)
    w = np.full(ts.size, 2.0)
    w[1::2] = 4.0
    w[0] = w[-1] = 1.0
    w *= (ts[1] - ts[0]) / 3.0
    Bs, As = [], []
    for t in ts:
        J, A = _integrals(t, h, taus)
        Bs.append(_signals(t)[0] - J)
        As.append(A)
    Bs, As = np.array(Bs), np.array(As)
    SB = np.einsum("k,kij->ij", w, Bs)
    SA = w @ As
    G = 2 * T * np.einsum("k,kij,kil->jl", w, Bs, Bs) - 2 * SB.T @ SB
    Z = 2 * T * np.einsum("k,kij,ki->j", w, Bs, As) - 2 * SB.T @ SA
    return G, Z, T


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
        held = taus[::int(round(h / 0.025))]
        acc, x = _run("simpson", h, steps, held)
        errs.append(np.abs(acc.gram(x)[0] - _reference(h, steps, held)[0]).max())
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
