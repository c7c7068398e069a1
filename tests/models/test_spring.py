"""The S1 spring (2.3)-(2.4): formulas, the Drake system, and how its constants were chosen."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import DiagramBuilder

from armlab.errors import ArmlabInputError
from armlab.models.arm import load_arm
from armlab.models.dynamics import ArmDynamics
from armlab.models.options import ModelOptions
from armlab.models.plant import add_arm as add_baxter
from armlab.models.plant import add_s1_springs
from armlab.models.spring import (
    DEFAULT_S1_SPRING,
    S1SpringParams,
    spring_displacement,
    spring_gravity_term,
    spring_gravity_term_dq,
    spring_potential,
    spring_term_function,
)
from armlab.models.spring_fit import fit_s1_spring, unconstrained_offset_spring

S1_RANGE = (-2.147, 1.047)


def test_default_constants_are_the_documented_fit():
    fitted, report = fit_s1_spring()
    assert DEFAULT_S1_SPRING.a == fitted.a and DEFAULT_S1_SPRING.b == fitted.b
    assert DEFAULT_S1_SPRING.x0 == fitted.x0
    assert DEFAULT_S1_SPRING.k_eq == pytest.approx(fitted.k_eq, rel=1e-9)
    assert report["rms_s1_torque_with_spring_nm"] < 0.5 * report["rms_s1_gravity_torque_nm"]


def test_default_spring_is_preloaded_over_the_whole_range():
    q2 = np.linspace(*S1_RANGE, 1001)
    assert np.all(spring_displacement(q2, DEFAULT_S1_SPRING) > 0.05)


@pytest.mark.parametrize("psi_sign", [-1, 1])
@given(q2=st.floats(*S1_RANGE))
def test_gravity_term_is_the_derivative_of_the_potential(psi_sign, q2):
    p = S1SpringParams(4000.0, 0.25, 0.06, 0.13, psi_sign)
    h = 1e-6
    numeric = (spring_potential(q2 + h, p) - spring_potential(q2 - h, p)) / (2 * h)
    assert spring_gravity_term(q2, p) == pytest.approx(numeric, rel=1e-6, abs=1e-6)
    # the scalar closure repeats the formula's operations: round-off only
    assert spring_term_function(p)(q2) == pytest.approx(spring_gravity_term(q2, p), rel=1e-15,
                                                        abs=1e-12)


@pytest.mark.parametrize("psi_sign", [-1, 1])
def test_derivative_of_the_gravity_term(psi_sign):
    p = S1SpringParams(4000.0, 0.25, 0.06, 0.13, psi_sign)
    q = np.linspace(-2.0, 1.0, 31)
    h = 1e-6
    num = (spring_gravity_term(q + h, p) - spring_gravity_term(q - h, p)) / (2 * h)
    assert np.allclose(spring_gravity_term_dq(q, p), num, rtol=1e-7, atol=1e-6)


def test_no_spring_has_no_closure():
    assert spring_term_function(None) is None


def test_spring_pushes_the_arm_up_where_gravity_pulls_it_down():
    dyn = ArmDynamics("right", ModelOptions())
    q = np.zeros(7)  # arm stretched horizontally: S1 gravity torque is largest
    assert dyn.gravity_links(q)[1] < -30.0
    assert 0.0 < dyn.spring_term(q)[1] < -dyn.gravity_links(q)[1]


def test_printed_psi_sign_admits_no_positive_stiffness_balancer():
    """Seed finding: with psi = -q2 the best gravity-offsetting spring has k < 0."""
    k_printed, _, rms_printed = unconstrained_offset_spring(-1, samples=4000)
    k_flipped, x0_flipped, rms_flipped = unconstrained_offset_spring(+1, samples=4000)
    assert k_printed < 0
    assert k_flipped > 0 and abs(x0_flipped) < 0.01  # a zero-free-length tension spring
    assert rms_printed < 1.0 and rms_flipped < 1.0


def _plant_with_spring(options):
    builder = DiagramBuilder()
    plant = builder.AddNamedSystem("plant", MultibodyPlant(0.0))
    add_baxter(plant, "right", options)
    plant.Finalize()
    spring = add_s1_springs(builder, plant, load_arm("right", options), options)
    builder.ExportInput(plant.get_actuation_input_port(), "actuation")
    return builder.Build(), plant, spring


def test_leaf_system_applies_minus_dP_dq_to_the_plant():
    options = ModelOptions()
    diagram, plant, spring = _plant_with_spring(options)
    assert spring is not None and spring.get_name() == "s1_spring"
    ctx = diagram.CreateDefaultContext()
    q = np.array([0.3, -0.4, 0.1, 1.0, -0.2, 0.5, 0.0])
    plant.SetPositions(plant.GetMyMutableContextFromRoot(ctx), q)
    tau = spring.get_output_port().Eval(spring.GetMyContextFromRoot(ctx))
    expected = np.zeros(7)
    expected[1] = -spring_gravity_term(q[1], options.spring)
    np.testing.assert_allclose(tau, expected, rtol=1e-14, atol=0)
    # forward dynamics of the diagram = Pinocchio's, which has the spring in G
    diagram.get_input_port(0).FixValue(ctx, np.zeros(7))
    qdd = diagram.EvalTimeDerivatives(ctx).get_vector().CopyToVector()[7:]
    expected_qdd = ArmDynamics("right", options).forward_dynamics(q, np.zeros(7), np.zeros(7))
    np.testing.assert_allclose(qdd, expected_qdd, rtol=1e-9, atol=1e-9)


def test_spring_can_be_switched_off():
    diagram, plant, spring = _plant_with_spring(ModelOptions(spring=None))
    assert spring is None
    assert np.all(ArmDynamics("right", ModelOptions(spring=None)).spring_term(np.zeros(7)) == 0)


def test_both_arms_get_a_spring():
    dyn = ArmDynamics("both")
    term = dyn.spring_term(np.zeros(14))
    assert np.count_nonzero(term) == 2 and term[1] == pytest.approx(term[8], rel=1e-14)


@pytest.mark.parametrize("kwargs,match", [
    (dict(k_eq=-1.0, x0=0.2, a=0.06, b=0.1), "k_eq"),
    (dict(k_eq=1.0, x0=float("nan"), a=0.06, b=0.1), "x0"),
    (dict(k_eq=1.0, x0=0.2, a=0.0, b=0.1), "spring a"),
    (dict(k_eq=1.0, x0=0.2, a=0.06, b=-0.1), "spring b"),
    (dict(k_eq=1.0, x0=0.2, a=0.06, b=0.1, psi_sign=0), "psi_sign"),
])
def test_bad_spring_constants(kwargs, match):
    with pytest.raises(ArmlabInputError, match=match):
        S1SpringParams(**kwargs)
