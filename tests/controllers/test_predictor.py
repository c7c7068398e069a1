"""Predictors of P(t) = X(t + D): model, integration order, (3.8)/(3.9) bookkeeping, O(1)."""

import numpy as np
import pytest

from armlab.controllers.predictor import (
    IntegralPredictor,
    RolloutPredictor,
    make_predictor,
)
from armlab.errors import ArmlabInputError
from armlab.models.dynamics import ArmDynamics
from armlab.models.kernels.reference import ArmModel, integrate_period
from armlab.models.options import ModelOptions

DYN = ArmDynamics("right")
Q0 = np.array([0.35, -0.24, 0.07, 0.82, -0.08, 0.99, -0.02])
TS = 0.01


def _inputs(n_steps, seed=0, jumpy=False):
    """Torques around the holding torque that accelerate every joint by ~1 rad/s^2,
    smooth (or with jumps every period)."""
    t = np.arange(n_steps) * TS
    acc = np.sin(np.outer(t, np.arange(1, 8)) + np.arange(7))
    if jumpy:
        acc = acc + np.random.default_rng(seed).normal(0, 0.5, acc.shape)
    return DYN.gravity(Q0) + acc @ DYN.mass_matrix(Q0).T


def _reference(x, inputs):
    m = ArmModel(DYN)
    q, v = x[:7].copy(), x[7:].copy()
    for tau in inputs:
        q, v = integrate_period(m, q, v, tau, TS, 16, "rk4")
    return np.concatenate([q, v])


@pytest.mark.parametrize("damping", [False, True])
def test_model_is_the_forward_dynamics(damping):
    dyn = ArmDynamics("right", ModelOptions(damping=damping))
    rng = np.random.default_rng(1)
    for _ in range(20):
        q, v, tau = rng.uniform(dyn.lower, dyn.upper), rng.normal(0, 1, 7), rng.normal(0, 5, 7)
        np.testing.assert_allclose(ArmModel(dyn).accel(q, v, tau),
                                   dyn.forward_dynamics(q, v, tau), rtol=1e-10, atol=1e-10)


@pytest.mark.parametrize("method,order,jumpy", [("euler", 1, False), ("heun", 2, False),
                                                ("midpoint", 2, False), ("heun2", 2, False),
                                                ("heun2", 2, True), ("rk4", 4, False)])
def test_rollout_converges_at_its_order(method, order, jumpy):
    x = np.concatenate([Q0, np.full(7, 0.2)])
    inputs = _inputs(40, jumpy=jumpy)
    ref = _reference(x, inputs)
    errs = []
    for sub in (2, 4):
        p = RolloutPredictor(DYN, TS, 40, substeps=sub, method=method)
        errs.append(np.abs(p.predict(x, inputs) - ref).max())
    ratio = errs[0] / errs[1]
    assert 2 ** order * 0.7 < ratio < 2 ** order * 1.5, (errs, ratio)


def test_integral_predictor_tracks_a_true_trajectory():
    """(3.8) recursively along an exact trajectory: P_k = X(t_k + D) to the quadrature's
    accuracy, from the initial window (3.9) on."""
    N, K = 30, 80
    u_init = DYN.gravity(Q0)
    inputs = np.vstack([np.tile(u_init, (N, 1)), _inputs(K)])  # line content, then commands
    xs = [np.concatenate([Q0, np.zeros(7)])]
    m = ArmModel(DYN)
    for tau in inputs:
        q, v = integrate_period(m, xs[-1][:7], xs[-1][7:], tau, TS, 16, "rk4")
        xs.append(np.concatenate([q, v]))
    xs = np.array(xs)
    # tolerances: ~3x the RK4 quadrature error over D = 0.3 s at 1 and 4 steps/period
    for pred, tol in ((IntegralPredictor(DYN, TS, N, method="rk4"), 1e-5),
                      (IntegralPredictor(DYN, TS, N, method="rk4", substeps=4), 5e-8),
                      (RolloutPredictor(DYN, TS, N, method="rk4"), 1e-5)):
        s = pred.initial_state(xs[0], u_init)
        worst = 0.0
        for k in range(K):
            # the arm's inputs on [t_k, t_k + D) are inputs[k:k + N]; the command sent at
            # t_{k-1} is inputs[k - 1 + N] (the line's initial content before that)
            u_last = inputs[k - 1 + N] if k > 0 else u_init
            p = pred.step(s, xs[k], u_last)
            worst = max(worst, np.abs(p - xs[k + N]).max())
        assert worst < tol, (pred.name, worst)


def test_at_rest_with_the_holding_torque_the_prediction_is_the_state():
    x0 = np.concatenate([Q0, np.zeros(7)])
    hold = DYN.gravity(Q0)
    for name in ("rollout", "integral"):
        p = make_predictor(name, DYN, TS, 100)
        s = p.initial_state(x0, hold)
        np.testing.assert_allclose(p.step(s, x0, hold), x0, atol=1e-12)


class _Counting(ArmModel):
    calls = 0

    def accel(self, q, v, tau):
        _Counting.calls += 1
        return super().accel(q, v, tau)


@pytest.mark.parametrize("method,per_step", [("rk4", 4), ("heun", 2)])
@pytest.mark.parametrize("backend", ["python", "compiled"])
def test_integral_step_is_o1(method, per_step, backend):
    x0 = np.concatenate([Q0, np.zeros(7)])
    for N in (10, 200):
        p = IntegralPredictor(DYN, TS, N, method=method, backend=backend)
        p.model = _Counting(DYN)
        s = p.initial_state(x0, DYN.gravity(Q0))
        _Counting.calls = 0
        counted = 0
        for _ in range(5):
            p.step(s, x0, DYN.gravity(Q0))
            counted += p.evaluations
        if backend == "python":
            counted = _Counting.calls
        assert counted == 5 * per_step


def test_integral_running_sum_has_no_drift():
    x0 = np.concatenate([Q0, np.zeros(7)])
    p = IntegralPredictor(DYN, TS, 7, method="rk4")
    s = p.initial_state(x0, DYN.gravity(Q0))
    rng = np.random.default_rng(3)
    for k in range(23):
        p.step(s, x0 + rng.normal(0, 1e-3, 14), DYN.gravity(Q0) + rng.normal(0, 0.1, 7))
    ring = s[p.layout['ring']].reshape(7, 14)
    np.testing.assert_allclose(s[p.layout['sum']], ring.sum(axis=0), rtol=0, atol=1e-12)


def test_rollout_uses_one_model_evaluation_per_period_with_heun2():
    """The reference backend, by counting pinocchio.aba calls (the compiled one counts
    its own: test_predictor_kernels.py)."""
    x0 = np.concatenate([Q0, np.zeros(7)])
    p = RolloutPredictor(DYN, TS, 100, method="heun2", backend="python")
    calls = []
    real = __import__("pinocchio").aba
    import armlab.models.kernels.reference as mod

    class Spy:
        def __getattr__(self, name):
            return getattr(__import__("pinocchio"), name)

        def aba(self, *a):
            calls.append(1)
            return real(*a)

    orig = mod.pin
    mod.pin = Spy()
    try:
        p.predict(x0, _inputs(100))
    finally:
        mod.pin = orig
    assert len(calls) == 100


@pytest.mark.parametrize("bad", [dict(name="magic"), dict(name="rollout", method="leapfrog"),
                                 dict(name="integral", method="heun2")])
def test_bad_predictor_options(bad):
    name = bad.pop("name")
    with pytest.raises(ArmlabInputError):
        p = make_predictor(name, DYN, TS, 10, **bad)
        p.step(p.initial_state(np.zeros(14), np.zeros(7)), np.zeros(14), np.zeros(7))


def test_reanchoring_gives_the_rollout_of_the_same_quadrature():
    x0 = np.concatenate([Q0, np.zeros(7)])
    u0 = DYN.gravity(Q0)
    N = 12
    integral = IntegralPredictor(DYN, TS, N, method="rk4", resync=5)
    rollout = RolloutPredictor(DYN, TS, N, method="rk4")
    si, sr = integral.initial_state(x0, u0), rollout.initial_state(x0, u0)
    rng = np.random.default_rng(2)
    for k in range(1, 16):
        x = x0 + rng.normal(0, 1e-3, 14)
        u = u0 + rng.normal(0, 0.2, 7)
        pi, pr = integral.step(si, x, u), rollout.step(sr, x, u)
        if k % 5 == 0:  # just re-anchored: the window is the roll-out from x
            np.testing.assert_allclose(pi, pr, rtol=0, atol=1e-12)
    with pytest.raises(ArmlabInputError, match="resync"):
        IntegralPredictor(DYN, TS, N, resync=-1)


@pytest.mark.parametrize("scheme,classes", [
    ("rollout", {"compiled": "CompiledRollout", "python": "ReferenceRollout"}),
    ("integral", {"compiled": "CompiledIntegral", "python": "ReferenceIntegral"})])
def test_one_class_per_backend_behind_one_interface(scheme, classes):
    """The scheme's constructor with ``backend=`` gives that backend's class; the two
    step the same state to the same prediction (to the ABA's round-off)."""
    import armlab.controllers.predictor as pr

    base = pr.RolloutPredictor if scheme == "rollout" else pr.IntegralPredictor
    made = {b: base(DYN, TS, 12, backend=b) for b in classes}
    for b, name in classes.items():
        assert type(made[b]).__name__ == name and isinstance(made[b], base)
        assert made[b].backend == b and made[b].describe()["backend"] == b
        assert type(make_predictor(scheme, DYN, TS, 12, backend=b)).__name__ == name
    rng = np.random.default_rng(3)
    x = np.concatenate([rng.uniform(-0.5, 0.5, 7), rng.uniform(-0.2, 0.2, 7)])
    u = DYN.gravity(x[:7])
    states = {b: p.initial_state(x, u) for b, p in made.items()}
    for _ in range(3):
        out = {b: made[b].step(states[b], x, u) for b in made}
        np.testing.assert_allclose(out["compiled"], out["python"], rtol=1e-12, atol=1e-12)
    with pytest.raises(ArmlabInputError, match="'gpu'"):
        base(DYN, TS, 12, backend="gpu")
