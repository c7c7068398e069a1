"""The n-DOF identifier alone: fixed inputs, advance, read the estimate and events."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from armlab.controllers.balsi_chain import (
    ChainBalsiIdentifier,
    backstepping_form,
    determined,
    quadratic_form,
)
from armlab.errors import ArmlabInputError
from armlab.models.base_regressor import baxter_base_regressor

_MODEL = {}


def _model():
    if not _MODEL:
        _MODEL["m"] = baxter_base_regressor("right")
    return _MODEL["m"]


def _identifier(model, theta0, **kw):
    lo = theta0 - 10 * (1 + np.abs(theta0))
    hi = theta0 + 10 * (1 + np.abs(theta0))
    args = dict(hold_period=0.01, period=0.05, V=(1.0, 0.1), a=(1.0, 0.1))
    args.update(kw)
    return ChainBalsiIdentifier(model, theta0, lo, hi, **args)


@pytest.mark.parametrize("quadrature", ["simpson", "trapezoid"])
def test_fixed_consistent_inputs_identify_the_excited_directions_exactly(quadrature):
    """Constant (q, qd) and the torque that keeps p constant, tau = known - D beta:
    exact data, so along what the data excite the estimate is exact; elsewhere it keeps
    theta0 (least increment)."""
    model, dyn = _model()
    rng = np.random.default_rng(4)
    beta = model.of_model(dyn.model)
    theta0 = beta * (1 + 0.3 * rng.uniform(-1, 1, model.p))
    q, v = rng.uniform(-1, 1, 7), rng.uniform(-1, 1, 7)
    _, D = model.momentum_rows(q, v)
    tau = model.known_torque(q, v) - D @ beta
    ident = _identifier(model, theta0, quadrature=quadrature)
    ctx = ident.CreateDefaultContext()
    ident.GetInputPort("state").FixValue(ctx, np.concatenate([q, v]))
    ident.GetInputPort("applied_torque").FixValue(ctx, tau)
    ident.GetInputPort("desired").FixValue(ctx, np.zeros(21))
    sim = Simulator(ident, ctx)
    sim.AdvanceTo(0.12)
    events = ident.events(sim.get_context())
    assert [e.reason for e in events] == ["period", "period"]
    np.testing.assert_allclose([e.time for e in events], [0.05, 0.10], atol=1e-12)
    th = ident.GetOutputPort("theta_hat").Eval(sim.get_context())
    # n equations at one state, one of them empty: T does not depend on S0's angle
    assert events[-1].rank == np.linalg.matrix_rank(D @ ident.Linv) == 6
    # exact data: the gate lets every resolved direction through
    assert [determined(e) for e in events] == [6, 6]
    np.testing.assert_allclose(D @ th, D @ beta, rtol=0, atol=1e-9 * np.abs(D @ beta).max())
    # the increment lies in the span the data resolve (identifier's coordinates)
    Ds = D @ ident.Linv
    inc = ident.internal(th - theta0)
    proj = Ds.T @ np.linalg.lstsq(Ds.T, inc, rcond=None)[0]
    np.testing.assert_allclose(inc, proj, rtol=0, atol=1e-9 * np.abs(inc).max())


def test_lyapunov_trigger_and_estimate_constant_between_events():
    model, dyn = _model()
    theta0 = model.of_model(dyn.model)
    ident = _identifier(model, theta0, period=10.0, a=(0.5, 0.05))
    ctx = ident.CreateDefaultContext()
    q = np.full(7, 0.2)
    ident.GetInputPort("state").FixValue(ctx, np.concatenate([q, np.zeros(7)]))
    ident.GetInputPort("applied_torque").FixValue(ctx, model.inverse_dynamics(
        theta0, q, np.zeros(7), np.zeros(7)))
    port = ident.GetInputPort("desired")
    port.FixValue(ctx, np.concatenate([q, np.zeros(14)]))
    sim = Simulator(ident, ctx)
    sim.AdvanceTo(0.05)
    assert ident.events(sim.get_context()) == ()
    # an error appears: V = |e1|^2 = 1e-4 exceeds V(0) + a(0) + floor = 0
    port.FixValue(sim.get_mutable_context(), np.concatenate([q - 0.01, np.zeros(14)]))
    sim.AdvanceTo(0.1)
    events = ident.events(sim.get_context())
    assert [e.reason for e in events] == ["lyapunov"]
    assert events[0].V == pytest.approx(7 * 1e-4)
    assert events[0].threshold_next == pytest.approx(1.5 * 7 * 1e-4)
    # the data are consistent with theta0 (the torque held the arm at rest): no change
    np.testing.assert_allclose(events[0].theta_after, theta0, rtol=0, atol=1e-9)


def test_backstepping_form_is_the_clf():
    P = backstepping_form(2.0, 3)
    e1, e2 = np.array([0.1, -0.2, 0.3]), np.array([0.5, 0.1, -0.4])
    E = np.concatenate([e1, e2])
    assert E @ P @ E == pytest.approx(0.5 * e1 @ e1 + 0.5 * (e2 + 2 * e1) @ (e2 + 2 * e1))


@pytest.mark.parametrize("kw,match", [
    (dict(a_floor=-1.0), "a_floor"),
    (dict(hold_period=0.0), "hold period"),
    (dict(period=-1.0), "period"),
    (dict(quadrature="midpoint"), "quadrature"),
    (dict(V=(1.0, -1.0)), "V must"),
])
def test_bad_settings_are_one_line(kw, match):
    model, dyn = _model()
    theta0 = model.of_model(dyn.model)
    with pytest.raises(ArmlabInputError, match=match) as info:
        _identifier(model, theta0, **kw)
    assert "\n" not in str(info.value)


def test_theta0_outside_the_box():
    model, dyn = _model()
    theta0 = model.of_model(dyn.model)
    with pytest.raises(ArmlabInputError, match="outside Theta"):
        ChainBalsiIdentifier(model, theta0, theta0 + 1, theta0 + 2, 0.01, 1.0)


def test_quadratic_form_shapes():
    assert quadratic_form("V", (1.0, 2.0), 2).shape == (4, 4)
    assert np.allclose(np.diag(quadratic_form("V", [1, 2, 3, 4], 2)), [1, 2, 3, 4])
    with pytest.raises(ArmlabInputError):
        quadratic_form("V", [1, 2, 3], 2)
