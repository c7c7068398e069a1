"""The URDF regressor (armlab.models.regressor): identities, base set, bad input."""

import re
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import MultibodyForces

from armlab.errors import ArmlabInputError
from armlab.models.regressor import (
    ArmRegressor,
    arm_regressor,
    base_parameters,
    serial_chain_model,
)
from armlab.models.regressor_check import check_arm, check_urdf

FIXTURE = Path(__file__).resolve().parents[1] / "data" / "six_dof_arm.urdf"
PENDULUM = Path(__file__).resolve().parents[1] / "data" / "pendulum.urdf"
TOL = 1e-9
_CACHE = {}


def _arm(name, friction=()):
    key = (name, tuple(friction))
    if key not in _CACHE:
        if name == "baxter":
            reg, _ = arm_regressor("right", friction=friction)
        elif name == "pendulum":
            reg = ArmRegressor(serial_chain_model(PENDULUM.read_text()), friction)
        else:
            reg = ArmRegressor(serial_chain_model(FIXTURE.read_text()), friction)
        _CACHE[key] = (reg, base_parameters(reg))
    return _CACHE[key]


unit = st.floats(0.0, 1.0)
state = st.tuples(*(st.lists(unit, min_size=7, max_size=7) for _ in range(3)))


def _state(reg, fractions):
    fq, fv, fa = (np.array(f[:reg.n]) for f in fractions)
    lo = np.maximum(reg.model.lowerPositionLimit, -np.pi)
    hi = np.minimum(reg.model.upperPositionLimit, np.pi)
    return lo + fq * (hi - lo), 4 * fv - 2, 10 * fa - 5


@pytest.mark.parametrize("arm,friction", [("baxter", ()), ("six_dof", ()),
                                          ("six_dof", ("viscous", "coulomb")),
                                          ("pendulum", ("viscous",))])
@settings(max_examples=120)
@given(fractions=state)
def test_regressors_times_parameters_are_the_model_dynamics(arm, friction, fractions):
    reg, base = _arm(arm, friction)
    m, d = reg.model, reg.model.createData()
    q, v, a = _state(reg, fractions)
    theta = reg.parameters_of()
    M = pin.crba(m, d, q)
    M = np.triu(M) + np.triu(M, 1).T
    C = pin.computeCoriolisMatrix(m, d, q, v)
    g = pin.computeGeneralizedGravity(m, d, q)
    fric = np.zeros(reg.n)
    if friction:
        fric = np.asarray(m.damping) * v + np.asarray(m.friction) * np.sign(v)
    tau = pin.rnea(m, d, q, v, a) + fric
    Phi, D = reg.momentum_rows(q, v)
    np.testing.assert_allclose(Phi @ theta, M @ v, rtol=0, atol=TOL)
    np.testing.assert_allclose(reg.coriolis_transpose(q, v) @ theta, C.T @ v, rtol=0, atol=TOL)
    np.testing.assert_allclose(reg.gravity(q) @ theta, g, rtol=0, atol=TOL)
    np.testing.assert_allclose(D @ theta, C.T @ v - g - fric, rtol=0, atol=TOL)
    np.testing.assert_allclose(reg.torque(q, v, a) @ theta, tau, rtol=0, atol=TOL)
    # Slotine-Li form: M a + C(q, v) w + G with the Christoffel C of Pinocchio
    w = np.roll(v, 1) - 0.3
    np.testing.assert_allclose(reg.slotine_li(q, v, w, a) @ theta,
                               M @ a + C @ w + g + fric, rtol=0, atol=TOL)
    # base columns with beta = K theta reproduce everything
    S, beta = base.columns, base.of(theta)
    np.testing.assert_allclose(Phi[:, S] @ beta, M @ v, rtol=0, atol=TOL)
    np.testing.assert_allclose(D[:, S] @ beta, C.T @ v - g - fric, rtol=0, atol=TOL)
    np.testing.assert_allclose(reg.torque(q, v, a)[:, S] @ beta, tau, rtol=0, atol=TOL)


def _drake_fixture():
    """Drake's plant of the fixture without joint damping or friction (Drake has no
    Coulomb friction and applies damping as a force element)."""
    plant = MultibodyPlant(0.0)
    text = re.sub(r'<dynamics [^>]*/>', "", FIXTURE.read_text())
    Parser(plant).AddModelsFromString(text, "urdf")
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("world_base"))
    plant.Finalize()
    return plant


@settings(max_examples=60)
@given(fractions=state)
def test_fixture_regressor_against_drakes_inverse_dynamics(fractions):
    """An oracle outside Pinocchio: Drake parses the same URDF (skew axes, offsets)."""
    reg, _ = _arm("six_dof")
    plant = _drake_fixture() if "drake" not in _CACHE else _CACHE["drake"]
    _CACHE["drake"] = plant
    ctx = plant.CreateDefaultContext()
    q, v, a = _state(reg, fractions)
    plant.SetPositions(ctx, q)
    plant.SetVelocities(ctx, v)
    forces = MultibodyForces(plant)
    plant.CalcForceElementsContribution(ctx, forces)   # gravity
    tau = plant.CalcInverseDynamics(ctx, a, forces)
    np.testing.assert_allclose(reg.torque(q, v, a) @ reg.parameters_of(), tau, rtol=0,
                               atol=TOL)


# the pendulum (one joint about y, gravity along -z): I_yy about the axis, m c_x, m c_z
@pytest.mark.parametrize("arm,expected", [("baxter", 43), ("six_dof", 38), ("pendulum", 3)])
def test_base_set_rank_is_clear_and_does_not_depend_on_the_samples(arm, expected):
    reg, base = _arm(arm)
    assert base.size == expected
    # a wide gap in the pivoted R: independent columns >= 0.1, dependent ones round-off
    assert base.r_diagonal[base.size - 1] > 0.1
    assert base.r_diagonal[base.size] < 1e-12
    other = base_parameters(reg, samples=30, seed=7)
    assert other.size == base.size
    # K is the identity on its own columns
    np.testing.assert_array_equal(base.K[:, base.columns], np.eye(base.size))
    # on fresh states the base columns have full column rank (Gram not rank-deficient)
    W = reg.stacked(*reg.random_states(20, seed=99))[:, base.columns]
    s = np.linalg.svd(W / np.linalg.norm(W, axis=0), compute_uv=False)
    assert s[-1] / s[0] > 1e-4
    # every base parameter acts on the joint torques (none is a round-off column)
    Y = np.vstack([reg.torque(q, v, a)[:, base.columns]
                   for q, v, a in zip(*reg.random_states(20, seed=98))])
    rms = np.sqrt(np.mean(Y * Y, axis=0))
    assert rms.min() > 1e-6 * rms.max()
    # and every full column is a combination of them: W_full = W_base K
    W_full = reg.stacked(*reg.random_states(20, seed=99))
    np.testing.assert_allclose(W @ base.K, W_full, rtol=0, atol=1e-9)


def test_base_expressions_name_their_full_parameters():
    reg, base = _arm("six_dof")
    exprs = base.expressions()
    assert len(exprs) == base.size
    for name, e in zip(base.names, exprs):
        assert e[name] == 1.0


@pytest.mark.parametrize("which", ["baxter", "six_dof", "pendulum"])
def test_check_report(which):
    out = (check_arm(samples=200) if which == "baxter"
           else check_urdf((PENDULUM if which == "pendulum" else FIXTURE).read_text(),
                           samples=200))
    assert {"samples", "parameters", "base_parameters", "max_abs_residual",
            "wall_s"} <= set(out)
    assert out["samples"] == 200
    assert out["max_abs_residual"] <= TOL
    assert out["parameters"] == 10 * len(out["joints"])


def test_chain_between_base_and_tip_of_a_tree():
    """Baxter's two-arm URDF is a tree: the right arm is the chain base -> right_hand."""
    from armlab.models.arm import load_arm

    text = load_arm("both").text
    model = serial_chain_model(text, base="base", tip="right_hand")
    assert [model.names[j] for j in range(1, model.njoints)] == \
        [f"right_{s}" for s in ("s0", "s1", "e0", "e1", "w0", "w1", "w2")]
    with pytest.raises(ArmlabInputError, match="2 chains below 'base'"):
        serial_chain_model(text)


@pytest.mark.parametrize("text,base,tip,match", [
    ("<robot name='x'><link name='a'/>", None, None, "not well-formed XML"),
    ("<robot name='x'><link name='a'/></robot>", None, None, "0 chains"),
    (None, None, "no_such_link", "no tip link 'no_such_link'"),
    (None, "link3", "link2", "is not below link 'link3'"),
])
def test_bad_input_is_one_line(text, base, tip, match):
    text = FIXTURE.read_text() if text is None else text
    with pytest.raises(ArmlabInputError, match=match) as info:
        serial_chain_model(text, base, tip)
    assert "\n" not in str(info.value)


def test_unknown_friction_kind():
    with pytest.raises(ArmlabInputError, match="friction"):
        ArmRegressor(serial_chain_model(FIXTURE.read_text()), ("stiction",))
