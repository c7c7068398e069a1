"""The two-link arm of Chapter 4: URDF + Drake against the seed's closed form (4.42)-(4.46),
Pinocchio and the Euler-Lagrange oracle; invariants; the regressors."""

import math

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pydrake.systems.primitives import Linearize

from armlab.errors import ArmlabInputError
from armlab.models import two_link as tl
from armlab.models.two_link_regressor import (
    momentum_and_coriolis_rows,
    momentum_regressor,
    slotine_li_regressor,
)
from armlab.verification.lagrange import LagrangeArm

# The seed's physical parameters (Sec. 4.3): the test oracle, typed here on purpose.
M1, L1, LC1, I1 = 1.0, 1.0, 0.5, 0.12
ME, LCE, IE, DELTA_E = 2.0, 0.6, 0.25, 0.0
G = 9.81
A1 = I1 + M1 * LC1**2 + IE + ME * LCE**2 + ME * L1**2
A2 = IE + ME * LCE**2
A3 = ME * L1 * LCE * math.cos(DELTA_E)
A4 = ME * L1 * LCE * math.sin(DELTA_E)


def seed_closed_form(q, v):
    """(4.42)-(4.44) verbatim, with the seed's numbers."""
    c2, s2 = math.cos(q[1]), math.sin(q[1])
    m11 = A1 + 2 * A3 * c2 + 2 * A4 * s2
    m12 = A2 + A3 * c2 + A4 * s2
    ch = A3 * s2 - A4 * c2
    M = np.array([[m11, m12], [m12, A2]])
    C = np.array([[-v[1] * ch, -(v[0] + v[1]) * ch], [v[0] * ch, 0.0]])
    Gv = np.array([-(M1 * LC1 + ME * L1) * G * math.cos(q[0]) - ME * G * LCE * math.cos(q[0] + q[1]),
                   -ME * G * LCE * math.cos(q[0] + q[1])])
    return M, C, Gv


def seed_minv_c(q, v):
    """M^-1 and M^-1 C as printed after (4.44) and in (4.45)-(4.46)."""
    a5 = A3 * math.cos(q[1]) + A4 * math.sin(q[1])
    a6 = A4 * math.cos(q[1]) - A3 * math.sin(q[1])
    den = a5**2 - A1 * A2 + A2**2
    minv = np.array([[-A2, a5 + A2], [a5 + A2, -2 * a5 - A1]]) / den
    s = v[0] + v[1]
    minv_c = np.array([[-a6 * (a5 * v[0] + A2 * s), -A2 * a6 * s],
                       [a6 * (a5 * (2 * v[0] + v[1]) + (A1 * v[0] + A2 * v[1])), a6 * (a5 + A2) * s]]) / den
    return minv, minv_c


@pytest.fixture(scope="module")
def plant():
    return tl.make_two_link_plant()


@pytest.fixture(scope="module")
def pin_model():
    model = pin.buildModelFromXML(tl.TWO_LINK_URDF.read_text())
    model.gravity.linear = np.array([0.0, 0.0, -G])
    return model, model.createData()


@pytest.fixture(scope="module")
def oracle():
    return LagrangeArm(tl.TWO_LINK_URDF.read_text(), list(tl.JOINTS), gravity=G)


def test_lumped_parameters_come_from_the_urdf(plant):
    p = tl.lumped_parameters(plant)
    np.testing.assert_allclose(p.theta, [3.34, 0.97, 1.2, 0.0], rtol=0, atol=1e-14)
    np.testing.assert_allclose(p.theta, [A1, A2, A3, A4], rtol=0, atol=1e-14)
    np.testing.assert_allclose(p.gravity, [(M1 * LC1 + ME * L1) * G, ME * LCE * G], rtol=1e-15)
    np.testing.assert_allclose(p.seed_theta, [3.34, 0.97, 1.44, 0.0], atol=1e-14)


angle = st.floats(-math.pi, math.pi)
rate = st.floats(-4.0, 4.0)


@settings(max_examples=40)
@given(q1=angle, q2=angle, v1=rate, v2=rate, t1=rate, t2=rate)
def test_drake_matches_the_seed_closed_form(plant, q1, q2, v1, v2, t1, t2):
    ctx = plant.CreateDefaultContext()
    q, v = np.array([q1, q2]), np.array([v1, v2])
    plant.SetPositions(ctx, q)
    plant.SetVelocities(ctx, v)
    M, C, Gv = seed_closed_form(q, v)
    np.testing.assert_allclose(plant.CalcMassMatrix(ctx), M, rtol=0, atol=1e-13)
    np.testing.assert_allclose(plant.CalcBiasTerm(ctx), C @ v, rtol=0, atol=1e-12)
    # Drake's gravity generalized force is on the right-hand side: G = -tau_g
    np.testing.assert_allclose(-plant.CalcGravityGeneralizedForces(ctx), Gv, rtol=0, atol=1e-12)
    # the library's closed form with parameters read from the plant
    p = tl.lumped_parameters(plant)
    np.testing.assert_allclose(tl.mass_matrix_array(q, p.theta), M, rtol=0, atol=1e-14)
    np.testing.assert_allclose(tl.coriolis_matrix(q2, v1, v2, p.theta), C, rtol=0, atol=1e-13)
    np.testing.assert_allclose(tl.gravity_vector(q1, q2, p.gravity), Gv, rtol=0, atol=1e-12)
    # forward dynamics: Drake's time derivatives against the closed form
    tau = np.array([t1, t2])
    plant.get_actuation_input_port().FixValue(ctx, tau)
    qdd = plant.EvalTimeDerivatives(ctx).CopyToVector()[2:]
    np.testing.assert_allclose(qdd, np.linalg.solve(M, tau - C @ v - Gv), rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(tl.forward_dynamics(q, v, tau, p.theta, p.gravity), qdd,
                               rtol=1e-10, atol=1e-10)


@settings(max_examples=40)
@given(q1=angle, q2=angle, v1=rate, v2=rate)
def test_pinocchio_and_lagrange_oracle_match(pin_model, oracle, q1, q2, v1, v2):
    model, data = pin_model
    q, v = np.array([q1, q2]), np.array([v1, v2])
    M, C, Gv = seed_closed_form(q, v)
    # continuous joints: Pinocchio's configuration is (cos q, sin q) per joint
    qp = np.array([math.cos(q1), math.sin(q1), math.cos(q2), math.sin(q2)])
    np.testing.assert_allclose(pin.crba(model, data, qp), M, rtol=0, atol=1e-13)
    np.testing.assert_allclose(pin.computeCoriolisMatrix(model, data, qp, v), C, rtol=0, atol=1e-13)
    np.testing.assert_allclose(pin.computeGeneralizedGravity(model, data, qp), Gv, rtol=0, atol=1e-12)
    np.testing.assert_allclose(oracle.mass_matrix(q), M, rtol=0, atol=1e-13)
    np.testing.assert_allclose(oracle.coriolis_matrix(q, v), C, rtol=0, atol=1e-13)
    np.testing.assert_allclose(oracle.gravity(q), Gv, rtol=0, atol=1e-12)


@settings(max_examples=40)
@given(q2=angle, v1=rate, v2=rate)
def test_seed_inverse_and_minv_c_are_right(q2, v1, v2):
    q, v = np.array([0.0, q2]), np.array([v1, v2])
    M, C, _ = seed_closed_form(q, v)
    minv, minv_c = seed_minv_c(q, v)
    np.testing.assert_allclose(minv, np.linalg.inv(M), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(minv_c, np.linalg.solve(M, C), rtol=1e-11, atol=1e-11)


@settings(max_examples=40)
@given(q2=angle, v1=rate, v2=rate)
def test_mass_matrix_spd_and_mdot_minus_2c_skew(oracle, q2, v1, v2):
    q, v = np.array([0.3, q2]), np.array([v1, v2])
    M, C, _ = seed_closed_form(q, v)
    assert np.all(np.linalg.eigvalsh(M) > 0.0)
    mdot = oracle.mass_matrix_dot(q, v)
    np.testing.assert_allclose(mdot, mdot.T, atol=1e-13)
    S = mdot - 2 * C
    np.testing.assert_allclose(S, -S.T, rtol=0, atol=1e-12)


params = st.lists(st.floats(-5.0, 5.0), min_size=4, max_size=4)


@settings(max_examples=60)
@given(q2=angle, v1=rate, v2=rate, w1=rate, w2=rate, c1=rate, c2=rate, th=params)
def test_regressors_are_exact_for_any_theta(q2, v1, v2, w1, w2, c1, c2, th):
    th = np.array(th)
    M = tl.mass_matrix_array([0.0, q2], th)
    C = tl.coriolis_matrix(q2, v1, v2, th)
    v, w, acc = np.array([v1, v2]), np.array([w1, w2]), np.array([c1, c2])
    np.testing.assert_allclose(momentum_regressor(q2, v1, v2) @ th, M @ v, atol=1e-12)
    rows = momentum_and_coriolis_rows(q2, v1, v2)  # the identifier's fused rows
    np.testing.assert_allclose(rows[:8].reshape(2, 4) @ th, M @ v, atol=1e-12)
    np.testing.assert_allclose(rows[8:].reshape(2, 4) @ th, C.T @ v, atol=1e-12)
    np.testing.assert_allclose(slotine_li_regressor(q2, v1, v2, w1, w2, c1, c2) @ th,
                               M @ acc + C @ w, atol=1e-12)


@settings(max_examples=30)
@given(q1=angle, q2=angle, v1=rate, v2=rate, t1=rate, t2=rate)
def test_momentum_form_pdot_is_tau_plus_ct_qd_minus_g(plant, oracle, q1, q2, v1, v2, t1, t2):
    """d/dt (M qd) = tau + C^T qd - G, with qdd from Drake and Mdot from the oracle."""
    ctx = plant.CreateDefaultContext()
    q, v, tau = np.array([q1, q2]), np.array([v1, v2]), np.array([t1, t2])
    plant.SetPositions(ctx, q)
    plant.SetVelocities(ctx, v)
    plant.get_actuation_input_port().FixValue(ctx, tau)
    qdd = plant.EvalTimeDerivatives(ctx).CopyToVector()[2:]
    M, C, Gv = seed_closed_form(q, v)
    pdot = oracle.mass_matrix_dot(q, v) @ v + M @ qdd
    np.testing.assert_allclose(pdot, tau + C.T @ v - Gv, rtol=1e-10, atol=1e-10)


def _linear_a(plant, q):
    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, q)
    plant.get_actuation_input_port().FixValue(ctx, [0.0, 0.0])
    lin = Linearize(plant, ctx, input_port_index=plant.get_actuation_input_port().get_index(),
                    output_port_index=plant.get_state_output_port().get_index())
    return lin.A()


def test_upright_is_the_fully_extended_unstable_equilibrium(plant):
    ctx = plant.CreateDefaultContext()
    for q in (tl.UPRIGHT, (0.5 * math.pi, 0.0)):
        plant.SetPositions(ctx, q)
        np.testing.assert_allclose(plant.CalcGravityGeneralizedForces(ctx), 0.0, atol=1e-12)
    up = np.linalg.eigvals(_linear_a(plant, np.array(tl.UPRIGHT)))
    down = np.linalg.eigvals(_linear_a(plant, np.array([0.5 * math.pi, 0.0])))
    assert up.real.max() > 1.0            # a real unstable pole
    assert abs(down.real).max() < 1e-9    # undamped oscillation hanging down
    # upright = highest point: the potential P with G = dP/dq is maximal there
    p = tl.lumped_parameters(plant)

    def potential(q1, q2):
        return -p.b1 * math.sin(q1) - p.b2 * math.sin(q1 + q2)

    assert potential(*tl.UPRIGHT) == pytest.approx(p.b1 + p.b2)


def test_bad_builder_inputs():
    with pytest.raises(ArmlabInputError, match="time_step"):
        tl.make_two_link_plant(time_step=-1.0)
    with pytest.raises(ArmlabInputError, match="gravity"):
        tl.make_two_link_plant(gravity=float("nan"))
