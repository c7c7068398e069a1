"""Three-way dynamics verification (Drake, Euler-Lagrange oracle, Pinocchio) and invariants."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from armlab.errors import ArmlabInputError
from armlab.models.dynamics import ArmDynamics
from armlab.models.options import ModelOptions
from armlab.verification.dynamics_check import ThreeWayCheck

TOL = 1e-9
unit = st.floats(0.0, 1.0)
states = st.tuples(st.lists(unit, min_size=7, max_size=7), st.lists(unit, min_size=7, max_size=7),
                   st.lists(unit, min_size=7, max_size=7))

_CHECKS = {}


def _check(arm, hand, damping):
    key = (arm, hand, damping)
    if key not in _CHECKS:
        _CHECKS[key] = ThreeWayCheck(arm, ModelOptions(hand=hand, damping=damping))
    return _CHECKS[key]


def _state(check, fractions):
    fq, fv, ft = (np.array(f) for f in fractions)
    p = check.pin
    q = p.lower + fq * (p.upper - p.lower)
    v = (2 * fv - 1) * p.velocity_limits
    tau = (2 * ft - 1) * p.effort_limits
    return q, v, tau


@settings(max_examples=200)
@given(fractions=states)
def test_three_way_agreement_over_200_random_states(fractions):
    check = _check("right", False, False)
    e = check.errors(*_state(check, fractions))
    assert e["drake_vs_lagrange"] <= TOL
    assert e["drake_vs_pinocchio"] <= TOL
    assert e["lagrange_vs_pinocchio"] <= TOL


@pytest.mark.parametrize("arm,hand,damping", [("left", False, False), ("right", True, True)])
@settings(max_examples=25)
@given(fractions=states)
def test_three_way_agreement_other_variants(arm, hand, damping, fractions):
    check = _check(arm, hand, damping)
    e = check.errors(*_state(check, fractions))
    assert max(e["drake_vs_lagrange"], e["drake_vs_pinocchio"], e["lagrange_vs_pinocchio"]) <= TOL
    assert e["inv_fwd_drake"] <= 1e-10 and e["inv_fwd_pin"] <= 1e-10


@settings(max_examples=100)
@given(fractions=states)
def test_invariants_spd_skew_inverse_forward(fractions):
    check = _check("right", False, False)
    e = check.errors(*_state(check, fractions))
    assert e["asymmetry"] <= 1e-12
    assert e["min_eig"] > 1e-5
    assert e["skew"] <= 1e-10 and e["skew_oracle"] <= 1e-10
    assert e["inv_fwd_drake"] <= 1e-10 and e["inv_fwd_pin"] <= 1e-10
    assert e["fwd_drake_vs_pin"] <= 1e-9


def test_oracle_disagrees_when_the_model_differs():
    """The check can fail: a heavier hand in one library shows up at once."""
    light = ThreeWayCheck("right", ModelOptions(hand=False))
    heavy = ArmDynamics("right", ModelOptions(hand=True))
    q = np.array([0.1, -0.5, 0.3, 1.2, 0.0, 0.7, 0.2])
    rel = np.linalg.norm(heavy.gravity(q) - light.oracle.gravity(q)) / np.linalg.norm(heavy.gravity(q))
    assert rel > 1e-4


def test_coriolis_matrix_reproduces_bias_and_is_christoffel():
    dyn = ArmDynamics()
    check = _check("right", False, False)
    rng = np.random.default_rng(3)
    q, v, _ = check.random_state(rng)
    C = dyn.coriolis_matrix(q, v)
    np.testing.assert_allclose(C @ v, dyn.bias(q, v), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(C, check.oracle.coriolis_matrix(q, v), rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(C, check.drake.coriolis_matrix(q, v), rtol=1e-10, atol=1e-12)


def test_dual_arm_dynamics_are_two_uncoupled_arms():
    both, right, left = ArmDynamics("both"), ArmDynamics("right"), ArmDynamics("left")
    q = np.linspace(-0.5, 0.6, 14)
    M = both.mass_matrix(q)
    np.testing.assert_allclose(M[:7, :7], right.mass_matrix(q[:7]), rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(M[7:, 7:], left.mass_matrix(q[7:]), rtol=1e-12, atol=1e-14)
    assert np.abs(M[:7, 7:]).max() == 0.0
    np.testing.assert_allclose(both.gravity(q), np.r_[right.gravity(q[:7]), left.gravity(q[7:])],
                               rtol=1e-12, atol=1e-12)


def test_hand_adds_its_weight_to_the_holding_torque():
    q = np.zeros(7)
    off = ArmDynamics("right", ModelOptions(hand=False)).gravity(q)
    on = ArmDynamics("right", ModelOptions(hand=True)).gravity(q)
    assert on[1] < off[1]  # heavier arm: more negative (upward) holding torque at S1


@pytest.mark.parametrize("bad,match", [
    (np.zeros(6), "must have 7 entries, got 6"),
    (np.zeros(8), "must have 7 entries, got 8"),
    ([0, 0, 0, float("nan"), 0, 0, 0], r"q\[3\] is nan"),
    ([0, 0, 0, 0, 0, float("inf"), 0], r"q\[5\] is inf"),
    (np.zeros((7, 1)), "1-D"),
    ("abc", "vector of numbers"),
])
def test_bad_joint_vectors_name_the_value(bad, match):
    with pytest.raises(ArmlabInputError, match=match):
        ArmDynamics().mass_matrix(bad)


def test_bad_velocity_is_named_v():
    with pytest.raises(ArmlabInputError, match=r"v\[0\] is nan"):
        ArmDynamics().bias(np.zeros(7), [float("nan")] + [0.0] * 6)


@pytest.mark.parametrize("factor", [0.8, 1.3])
def test_a_perturbed_model_is_a_copy_that_leaves_the_nominal_alone(factor):
    """The perturbations start from dyn.copy() (no second parse of the URDF): the copy
    has its own Pinocchio model, so scaling it changes it alone, and it equals a model
    parsed afresh, bit for bit."""
    from armlab.models.perturb import scale_link_masses

    dyn = ArmDynamics("right")
    q = np.linspace(-0.4, 0.5, dyn.n)
    M0 = dyn.mass_matrix(q)
    copy = dyn.copy()
    assert copy.model is not dyn.model and copy.data is not dyn.data
    assert copy.mass_matrix(q).tobytes() == ArmDynamics("right").mass_matrix(q).tobytes()
    scaled = scale_link_masses(dyn, factor)
    assert dyn.mass_matrix(q).tobytes() == M0.tobytes()
    np.testing.assert_allclose(scaled.mass_matrix(q), factor * M0, rtol=1e-12, atol=1e-12)
