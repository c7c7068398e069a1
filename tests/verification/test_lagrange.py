"""The Euler-Lagrange oracle itself, against a two-link arm's closed form."""

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from armlab.verification.lagrange import LagrangeArm

M1, M2, L1, LC1, LC2, I1, I2, G = 1.3, 0.8, 0.9, 0.4, 0.35, 0.11, 0.07, 9.81

TWO_LINK = f"""<robot name="two_link">
  <link name="base"/>
  <link name="l1"><inertial><origin xyz="{LC1} 0 0"/><mass value="{M1}"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="{I1}" iyz="0" izz="0.02"/></inertial></link>
  <link name="l2"><inertial><origin xyz="{LC2} 0 0"/><mass value="{M2}"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="{I2}" iyz="0" izz="0.03"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 -1 0"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="{L1} 0 0"/><axis xyz="0 -1 0"/></joint>
</robot>"""


def closed_form(q, v):
    c2, s2 = math.cos(q[1]), math.sin(q[1])
    m11 = I1 + I2 + M1 * LC1**2 + M2 * (L1**2 + LC2**2 + 2 * L1 * LC2 * c2)
    m12 = I2 + M2 * (LC2**2 + L1 * LC2 * c2)
    m22 = I2 + M2 * LC2**2
    h = M2 * L1 * LC2 * s2
    C = np.array([[-h * v[1], -h * (v[0] + v[1])], [h * v[0], 0.0]])
    g1 = (M1 * LC1 + M2 * L1) * G * math.cos(q[0]) + M2 * LC2 * G * math.cos(q[0] + q[1])
    g2 = M2 * LC2 * G * math.cos(q[0] + q[1])
    return np.array([[m11, m12], [m12, m22]]), C, np.array([g1, g2])


angle = st.floats(-math.pi, math.pi)
rate = st.floats(-3.0, 3.0)


@settings(max_examples=60)
@given(q1=angle, q2=angle, v1=rate, v2=rate)
def test_oracle_matches_two_link_closed_form(q1, q2, v1, v2):
    oracle = LagrangeArm(TWO_LINK, ["j1", "j2"], gravity=G)
    q, v = np.array([q1, q2]), np.array([v1, v2])
    M, C, g = closed_form(q, v)
    np.testing.assert_allclose(oracle.mass_matrix(q), M, rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(oracle.coriolis_matrix(q, v), C, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(oracle.gravity(q), g, rtol=1e-13, atol=1e-12)


def test_mass_matrix_derivative_is_exact_not_finite_difference():
    oracle = LagrangeArm(TWO_LINK, ["j1", "j2"], gravity=G)
    q = np.array([0.3, 0.9])
    dM = oracle.mass_matrix_derivatives(q)
    exact_d_m11_dq2 = -2 * M2 * L1 * LC2 * math.sin(q[1])
    assert dM[1][0, 0] == pytest.approx(exact_d_m11_dq2, rel=1e-14)
    assert np.abs(dM[0]).max() < 1e-15  # M does not depend on q1 (round-off only)


# A vertical slider (q1, m) carrying a link that turns about +y (q2, rad):
# com2 = (LC2 cos q2, 0, q1 - LC2 sin q2), so
# M = [[M1 + M2, -M2 LC2 cos q2], [-M2 LC2 cos q2, M2 LC2^2 + I2]],
# G = [(M1 + M2) g, -M2 g LC2 cos q2], C = [[0, M2 LC2 sin q2 qd2], [0, 0]].
SLIDER = f"""<robot name="slider">
  <link name="base"/>
  <link name="l1"><inertial><mass value="{M1}"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <link name="l2"><inertial><origin xyz="{LC2} 0 0"/><mass value="{M2}"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="{I2}" iyz="0" izz="0.03"/></inertial></link>
  <joint name="lift" type="prismatic"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/></joint>
  <joint name="hinge" type="revolute"><parent link="l1"/><child link="l2"/><axis xyz="0 1 0"/></joint>
</robot>"""


@settings(max_examples=40)
@given(q1=st.floats(-1.0, 1.0), q2=angle, v1=rate, v2=rate)
def test_oracle_matches_slider_closed_form(q1, q2, v1, v2):
    oracle = LagrangeArm(SLIDER, ["lift", "hinge"], gravity=G)
    q, v = np.array([q1, q2]), np.array([v1, v2])
    c2, s2 = math.cos(q2), math.sin(q2)
    M = np.array([[M1 + M2, -M2 * LC2 * c2], [-M2 * LC2 * c2, M2 * LC2**2 + I2]])
    C = np.array([[0.0, M2 * LC2 * s2 * v2], [0.0, 0.0]])
    g = np.array([(M1 + M2) * G, -M2 * G * LC2 * c2])
    np.testing.assert_allclose(oracle.mass_matrix(q), M, rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(oracle.coriolis_matrix(q, v), C, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(oracle.gravity(q), g, rtol=1e-13, atol=1e-12)


LOCKED_HAND = Path(__file__).resolve().parents[1] / "data" / "many_locked_joints_arm.urdf"


def test_welded_links_are_lumped_into_one_body_per_joint():
    """A hand of 36 locked fingers rides on the last link: the oracle sums it into that
    body once, so its per-state cost follows the chain's 2 joints, not 39 links."""
    from armlab.models.arm import load_arm
    from armlab.models.options import ModelOptions

    chain = load_arm("right", ModelOptions(urdf=LOCKED_HAND, tip="fore"))
    oracle = LagrangeArm(chain.text, chain.joint_names)
    moving = {k: v for k, v in oracle._inertials.items() if oracle._upstream.get(k)}
    assert sorted(moving) == ["fore", "upper"]
    assert moving["fore"].mass == pytest.approx(0.8 + 0.4 + 36 * 0.01, abs=1e-12)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_lumped_oracle_matches_pinocchio_on_a_locked_hand(seed):
    """Lumping by the parallel-axis theorem is exact: M, G, and C agree with
    Pinocchio (which merges fixed joints by its own code) to round-off."""
    from armlab.models.dynamics import ArmDynamics
    from armlab.models.options import ModelOptions

    dyn = ArmDynamics("right", ModelOptions(urdf=LOCKED_HAND, tip="fore"))
    oracle = LagrangeArm(dyn.chain.text, dyn.joint_names)
    rng = np.random.default_rng(seed)
    q, v = rng.uniform(-2, 2, 2), rng.uniform(-2, 2, 2)
    np.testing.assert_allclose(oracle.mass_matrix(q), dyn.mass_matrix(q), rtol=1e-12,
                               atol=1e-14)
    np.testing.assert_allclose(oracle.gravity(q), dyn.gravity(q), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(oracle.coriolis_matrix(q, v), dyn.coriolis_matrix(q, v),
                               rtol=1e-10, atol=1e-13)


def test_cached_mass_matrix_derivatives_follow_q():
    """The kept dM/dq is the one of the q asked for, and callers cannot spoil it."""
    from armlab.models.arm import load_arm
    from armlab.models.options import ModelOptions

    chain = load_arm("right", ModelOptions(urdf=LOCKED_HAND, tip="fore"))
    oracle = LagrangeArm(chain.text, chain.joint_names)
    a = oracle.mass_matrix_derivatives([0.3, -0.2])
    a[:] = 0.0
    b = oracle.mass_matrix_derivatives([0.3, -0.2])
    c = oracle.mass_matrix_derivatives([0.1, 0.5])
    assert np.abs(b).max() > 0
    np.testing.assert_array_equal(b, oracle._terms([0.3, -0.2], True)[1])
    np.testing.assert_array_equal(c, oracle._terms([0.1, 0.5], True)[1])
