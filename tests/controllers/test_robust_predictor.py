"""The observer-corrected predictor alone: observer poles, kernels, disturbance
rejection on a model plant, the LeafSystem's update against its array step."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from armlab.controllers.feedback_linearization import KappaLaw, TrackingGains
from armlab.controllers.local_loop import local_loop_model
from armlab.controllers.predictor_kernels import METHOD_CODES, KernelModel, period_kernel, \
    rollout_kernel
from armlab.controllers.robust_kernels import period_rate_kernel, rollout_rate_kernel
from armlab.controllers.robust_predictor import (
    HeldKappaLaw,
    RobustPredictorController,
    observer_gains,
)
from armlab.diagrams.pick_place_path import PickPlacePath
from armlab.errors import ArmlabInputError
from armlab.models.dynamics import ArmDynamics

T = 0.01


@pytest.fixture(scope="module")
def model():
    return local_loop_model(ArmDynamics("right"), np.zeros(7))


@pytest.mark.parametrize("order, rate, rd", [(1, 15.0, 15.0), (1, 15.0, 2.0), (2, 20.0, 1.0)])
def test_observer_gains_place_the_error_poles(order, rate, rd):
    lg = observer_gains(rate, T, rd, order)
    m = 2 + order
    A = np.eye(m)
    A[0, 1], A[0, 2], A[1, 2] = T, T * T / 2, T
    if order == 2:
        A[0, 3], A[1, 3], A[2, 3] = T ** 3 / 4, T * T / 2, T
    C = np.zeros((1, m))
    C[0, 0] = 1.0
    eig = np.sort(np.linalg.eigvals((np.eye(m) - np.outer(lg, C)) @ A).real)
    expect = np.sort([np.exp(-rate * T)] * 2 + [np.exp(-rd * T)] * order)
    np.testing.assert_allclose(eig, expect, atol=2e-4)  # repeated roots: sqrt(eps)-ish
    with pytest.raises(ArmlabInputError):
        observer_gains(rate, T, rd, 3)


def test_rate_kernels_with_zero_rate_are_the_predictor_kernels(model):
    k = KernelModel(ArmDynamics("right"))
    rng = np.random.default_rng(0)
    x = np.concatenate([PickPlacePath().q(1.0), rng.normal(0, 0.2, 7)])
    inputs = rng.normal(0, 2.0, (11, 7)) + ArmDynamics("right").gravity(x[:7])
    a, b = np.empty(14), np.empty(14)
    rollout_rate_kernel(k.chain, k.extra, 0.0, x, inputs, T, 1, a)
    rollout_kernel(k.chain, k.extra, METHOD_CODES["heun2"], x, inputs, T, 1, b)
    np.testing.assert_allclose(a, b, rtol=1e-13, atol=1e-13)
    q1, v1, q2, v2 = x[:7].copy(), x[7:].copy(), x[:7].copy(), x[7:].copy()
    period_rate_kernel(k.chain, k.extra, 0.0, q1, v1, inputs[0].copy(), T)
    period_kernel(k.chain, k.extra, METHOD_CODES["rk4"], q2, v2, inputs[0].copy(), T, 1)
    np.testing.assert_allclose(np.r_[q1, v1], np.r_[q2, v2], rtol=1e-13, atol=1e-13)


def test_rate_kernel_converges_to_the_damped_motion(model):
    """qdd = f - c qd: the roll-out converges (second order) to a fine RK4 reference."""
    k = KernelModel(model)
    rate = 30.0
    x = np.concatenate([PickPlacePath().q(2.0), np.linspace(-0.3, 0.3, 7)])
    # torques that accelerate every joint by ~1 rad/s^2 (W2's inertia is 3e-4 kg m^2)
    inputs = np.tile(model.mass_matrix(x[:7]) @ np.linspace(1.0, -1.0, 7), (20, 1))
    q, v = x[:7].copy(), x[7:].copy()
    for tau in inputs:  # reference: RK4 with 64 steps a period
        for _ in range(64):
            period_rate_kernel(k.chain, k.extra, rate, q, v, tau.copy(), T / 64)
    ref = np.r_[q, v]
    errs = []
    for sub in (1, 2, 4):
        out = np.empty(14)
        rollout_rate_kernel(k.chain, k.extra, rate, x, inputs, T, sub, out)
        errs.append(np.abs(out - ref).max())
    assert errs[2] < errs[1] < errs[0] < 1e-3
    assert errs[0] / errs[2] > 8.0  # second order: 16 ideally


def _controller(model, correction="observer", rate=0.0, Nt=20, **kw):
    law = KappaLaw(model, TrackingGains.of(3.0, 3.0))
    x0 = np.concatenate([PickPlacePath().start, np.zeros(7)])
    return RobustPredictorController(HeldKappaLaw(law, T, rate), T, Nt, correction=correction,
                                     observer_rate=15.0, disturbance_rate=3.0,
                                     damping_rate=rate, initial_state=x0, **kw), x0


@pytest.mark.parametrize("rate", [0.0, 20.0])
def test_observer_learns_a_constant_torque_the_model_lacks(model, rate):
    """Closed loop on the model itself plus an unknown constant torque, Nt periods of
    input delay: d^ converges to it and the arm settles where it is told to."""
    ctrl, x0 = _controller(model, rate=rate)
    k = KernelModel(model)
    d_true = np.array([2.0, -3.0, 0.5, 1.0, 0.05, -0.05, 0.001])
    q_goal = x0[:7] + 0.05
    desired = np.concatenate([q_goal, np.zeros(14)])
    L = ctrl._Nt + 1
    hist, est, dhat = np.zeros(7 * L), x0.copy(), np.zeros(7)
    ring, ddot = np.tile(x0[:7], ctrl._Nt), np.zeros(7)
    q, v = x0[:7].copy(), np.zeros(7)
    for _ in range(1500):
        applied = hist[7:14].copy()  # u_{k-Nt} acts over [t_k, t_{k+1})
        ctrl.step(np.r_[q, v], desired, hist, est, dhat, ring, ddot)
        period_rate_kernel(k.chain, k.extra, rate, q, v, applied + d_true, T)
    np.testing.assert_allclose(dhat, d_true, rtol=2e-3, atol=2e-4)
    np.testing.assert_allclose(q, q_goal, atol=1e-3)


def test_leaf_system_update_is_its_array_step(model):
    ctrl, x0 = _controller(model, rate=20.0, Nt=10)
    ctx = ctrl.CreateDefaultContext()
    x = x0 + np.r_[np.full(7, 0.01), np.full(7, -0.02)]
    s = PickPlacePath().sample(1.0)
    d = np.concatenate([s.q, s.v, s.a])
    ctrl.GetInputPort("state").FixValue(ctx, x)
    ctrl.GetInputPort("desired").FixValue(ctx, d)
    hist, est = np.zeros(77), x0.copy()
    dhat, ring, ddot = np.zeros(7), np.tile(x0[:7], 10), np.zeros(7)
    u, p = ctrl.step(x, d, hist, est, dhat, ring, ddot)
    sim = Simulator(ctrl, ctx)
    sim.AdvanceTo(0.5 * T)  # the periodic update at t = 0
    out = sim.get_context()
    np.testing.assert_array_equal(ctrl.GetOutputPort("commanded_torque").Eval(out), u)
    np.testing.assert_array_equal(ctrl.GetOutputPort("prediction").Eval(out), p)
    np.testing.assert_array_equal(ctrl.GetOutputPort("disturbance_estimate").Eval(out), dhat)
    np.testing.assert_array_equal(ctrl.GetOutputPort("estimate").Eval(out), est)


def test_held_kappa_without_damping_is_kappa():
    dyn = ArmDynamics("right")
    law = KappaLaw(dyn, TrackingGains.of(3.0, 2.0))
    held = HeldKappaLaw(law, T)
    q, v = PickPlacePath().q(2.0), np.full(7, 0.1)
    args = (q + 0.01, v + 0.02, np.full(7, 0.3))
    np.testing.assert_array_equal(held(q, v, *args), law(q, v, *args))


@pytest.mark.parametrize("bad", [dict(correction="smith"), dict(rate=-1.0),
                                 dict(initial_disturbance=[1.0, 2.0]), dict(method="rk4")])
def test_controller_rejects_bad_settings(model, bad):
    with pytest.raises(ArmlabInputError):
        _controller(model, **bad)
