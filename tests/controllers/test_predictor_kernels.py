"""The compiled predictor steps reproduce the NumPy/Pinocchio reference to round-off."""

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from armlab.controllers.predictor import (
    METHODS,
    IntegralPredictor,
    RolloutPredictor,
    make_predictor,
)
from armlab.errors import ArmlabInputError
from armlab.models.dynamics import ArmDynamics
from armlab.models.kernels.arm_model import KernelModel
from armlab.models.options import ModelOptions
from armlab.models.perturb import scale_link_masses

DYN = ArmDynamics("right")
Q0 = np.array([0.35, -0.24, 0.07, 0.82, -0.08, 0.99, -0.02])
X0 = np.concatenate([Q0, np.zeros(7)])
TS = 0.01
#: ||compiled - reference||_inf <= REL ||reference||_inf: the ABA's round-off, carried
#: through the roll-out (observed 1e-14 at most)
REL = 1e-12
BUFFERS = Path(__file__).parents[1] / "data" / "predictor_buffers.npz"


def _rel(a, ref):
    return np.abs(a - ref).max() / np.abs(ref).max()


def _pair(name, dyn=DYN, N=31, **kw):
    return (make_predictor(name, dyn, TS, N, **kw),
            make_predictor(name, dyn, TS, N, backend="python", **kw))


def _drive(pc, pp, steps, seed=0, x0=X0, u0=None, period_noise=1.0):
    """Step both predictors over the same random states and torques; worst relative
    gap of the predictions and of the predictor states."""
    u0 = DYN.gravity(x0[:7]) if u0 is None else u0
    sc, sp = pc.initial_state(x0, u0), pp.initial_state(x0, u0)
    rng = np.random.default_rng(seed)
    worst = worst_s = 0.0
    for _ in range(steps):
        x = x0 + period_noise * np.concatenate([rng.normal(0, 0.05, 7), rng.normal(0, 0.3, 7)])
        u = u0 + rng.normal(0, 2.0, 7)
        a, b = pc.step(sc, x, u), pp.step(sp, x, u)
        assert np.all(np.isfinite(b))
        worst = max(worst, _rel(a, b))
        worst_s = max(worst_s, np.abs(sc - sp).max() / max(1.0, np.abs(sp).max()))
    return worst, worst_s


@pytest.mark.parametrize("method", [m for m in METHODS])
@pytest.mark.parametrize("substeps", [1, 3])
def test_rollout_equals_the_reference(method, substeps):
    worst, worst_s = _drive(*_pair("rollout", method=method, substeps=substeps), 12)
    assert worst <= REL and worst_s == 0.0  # the buffer is copied, not computed


@pytest.mark.parametrize("method,substeps,resync", [("rk4", 1, 0), ("rk4", 1, 7),
                                                    ("heun", 2, 0), ("midpoint", 1, 5),
                                                    ("euler", 1, 0),
                                                    ("symplectic_euler", 2, 3)])
def test_integral_equals_the_reference(method, substeps, resync):
    """40 steps with N = 31: covers the window's re-summation and re-anchoring."""
    worst, worst_s = _drive(*_pair("integral", method=method, substeps=substeps,
                                   resync=resync), 40)
    assert worst <= REL and worst_s <= REL


@pytest.mark.parametrize("options", [ModelOptions(spring=None), ModelOptions(damping=True),
                                     ModelOptions(hand=True)])
def test_model_variants_equal_the_reference(options):
    """No spring, damping (at a step the light wrist's damping allows), the hand."""
    dyn = ArmDynamics("right", options)
    for name in ("rollout", "integral"):
        pc = make_predictor(name, dyn, 2e-4, 20)
        pp = make_predictor(name, dyn, 2e-4, 20, backend="python")
        worst, _ = _drive(pc, pp, 6, u0=dyn.gravity(Q0))
        assert worst <= REL, (name, worst)


def test_perturbed_model_is_read():
    dyn = scale_link_masses(DYN, 1.1)
    pc, pp = _pair("rollout", dyn=dyn)
    assert _drive(pc, pp, 4)[0] <= REL
    exact = make_predictor("rollout", DYN, TS, 31)
    s1, s2 = pc.initial_state(X0, DYN.gravity(Q0)), exact.initial_state(X0, DYN.gravity(Q0))
    assert np.abs(pc.step(s1, X0, DYN.gravity(Q0)) - exact.step(s2, X0, DYN.gravity(Q0))).max() \
        > 1e-3


@settings(max_examples=60)
@given(f=st.lists(st.floats(0.0, 1.0), min_size=21, max_size=21), seed=st.integers(0, 2**16))
def test_model_evaluation_equals_armmodel(f, seed):
    from armlab.models.kernels.reference import ArmModel

    f = np.asarray(f).reshape(3, 7)
    q = DYN.lower + f[0] * (DYN.upper - DYN.lower)
    v = (2 * f[1] - 1) * DYN.velocity_limits
    tau = (2 * f[2] - 1) * DYN.effort_limits
    ref = ArmModel(DYN).accel(q, v, tau)
    assert _rel(KernelModel(DYN).accel(q, v, tau), ref) <= REL


def _recorded():
    data = np.load(BUFFERS)
    labels = sorted({k.split("/")[0] for k in data.files})
    return data, labels


@pytest.mark.parametrize("label", _recorded()[1])
def test_recorded_closed_loop_steps_are_reproduced(label):
    """Steps recorded in closed loop with the implementation before the kernels
    (tests/data/make_predictor_buffers.py): same P to round-off, same buffer push."""
    data, _ = _recorded()
    x, s, u, p = (data[f"{label}/{k}"] for k in "xsup")
    delay, sub, resync = data[f"{label}/config"]
    N = int(round(delay / TS))
    method = "heun2" if "heun2" in label else "rk4"
    if label.startswith("rollout"):
        pred = RolloutPredictor(DYN, TS, N, substeps=int(sub), method=method)
    else:
        pred = IntegralPredictor(DYN, TS, N, method=method, substeps=int(sub),
                                 resync=int(resync))
    for k in range(len(x)):
        state = s[k].copy()
        out = pred.step(state, x[k], u[k])
        assert _rel(out, p[k]) <= REL, (label, k, _rel(out, p[k]))
        if label.startswith("rollout"):
            assert np.array_equal(state[:-7], s[k][7:]) and np.array_equal(state[-7:], u[k])


def test_evaluation_counts():
    """heun2: one model evaluation per period; the integral step is O(1) in N."""
    for N in (10, 100):
        p = RolloutPredictor(DYN, TS, N, method="heun2")
        p.step(p.initial_state(X0, DYN.gravity(Q0)), X0, DYN.gravity(Q0))
        assert p.evaluations == N
        for resync, per_step in ((0, 4), (N, 4 + 4 * N)):
            q = IntegralPredictor(DYN, TS, N, method="rk4", resync=resync)
            s = q.initial_state(X0, DYN.gravity(Q0))
            counts = []
            for _ in range(N):
                q.step(s, X0, DYN.gravity(Q0))
                counts.append(q.evaluations)
            assert counts[:-1] == [4] * (N - 1) and counts[-1] == per_step


def test_bad_backend_and_state():
    with pytest.raises(ArmlabInputError, match="backend"):
        make_predictor("rollout", DYN, TS, 10, backend="fortran")
    p = make_predictor("rollout", DYN, TS, 10)
    with pytest.raises(ArmlabInputError, match="predictor state"):
        p.step(np.zeros(69), X0, np.zeros(7))
    with pytest.raises(ArmlabInputError, match="predictor state"):
        p.step(np.zeros(70, dtype=np.float32), X0, np.zeros(7))
    with pytest.raises(ArmlabInputError, match="inputs"):
        p.predict(X0, np.zeros((10, 6)))
    with pytest.raises(ArmlabInputError, match="heun2"):
        IntegralPredictor(DYN, TS, 10, method="heun2")


@pytest.mark.parametrize("urdf", ["examples/data/lab6.urdf", "tests/data/unaligned_arm.urdf"])
@pytest.mark.parametrize("name,method", [("rollout", "heun2"), ("rollout", "rk4"),
                                         ("integral", "rk4")])
def test_arms_without_the_spring_equal_the_reference(urdf, name, method):
    """Any serial revolute arm (no S1 spring, joints about other axes): both backends."""
    dyn = ArmDynamics(options=ModelOptions(urdf=Path(__file__).parents[2] / urdf))
    assert dyn.spring is None and dyn.spring_indices == ()
    lo, hi = dyn.sampling_bounds()
    q0 = 0.5 * (lo + hi) + 0.1
    x0 = np.concatenate([q0, np.zeros(dyn.n)])
    u0 = dyn.gravity(q0)
    pc = make_predictor(name, dyn, TS, 15, method=method)
    pp = make_predictor(name, dyn, TS, 15, method=method, backend="python")
    sc, sp = pc.initial_state(x0, u0), pp.initial_state(x0, u0)
    rng = np.random.default_rng(5)
    for _ in range(20):
        x = x0 + np.concatenate([rng.normal(0, 0.05, dyn.n), rng.normal(0, 0.3, dyn.n)])
        u = u0 + rng.normal(0, 0.5, dyn.n)
        a, b = pc.step(sc, x, u), pp.step(sp, x, u)
        assert np.all(np.isfinite(b)) and _rel(a, b) <= REL
