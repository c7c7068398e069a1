"""Any serial revolute arm, canonicalized to revolute-z joints, gives Pinocchio's
joint-space dynamics through every compiled kernel; other joints are refused in one line."""

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from armlab.errors import ArmlabInputError
from armlab.models.dynamics import ArmDynamics
from armlab.models.kernels import reference as ref
from armlab.models.kernels.aba import CompiledABA
from armlab.models.kernels.chain import ChainConstants, axis_rotation
from armlab.models.kernels.rnea import BatchedRNEA
from armlab.models.options import ModelOptions

ROOT = Path(__file__).resolve().parents[3]
LAB6 = ROOT / "examples" / "data" / "lab6.urdf"
SKEW5 = ROOT / "tests" / "data" / "unaligned_arm.urdf"
#: ||compiled - Pinocchio||_inf <= REL ||Pinocchio||_inf (observed <= 1e-15)
REL = 1e-12

_ARMS = {}


def _arm(name):
    if name not in _ARMS:
        urdf = {"lab6": LAB6, "skew5": SKEW5}[name]
        _ARMS[name] = ArmDynamics(options=ModelOptions(urdf=urdf))
    return _ARMS[name]


def _rel(a, b):
    return np.abs(a - b).max() / max(1.0, np.abs(b).max())


def test_the_fixture_has_every_kind_of_revolute_joint():
    kinds = {_arm("skew5").model.joints[i].shortname() for i in range(1, 6)}
    assert kinds == {"JointModelRevoluteUnaligned", "JointModelRX"}
    axes = ChainConstants.from_model(_arm("skew5").model).axes
    assert np.allclose(axes[0], [0.6, 0.0, 0.8]) and np.allclose(axes[3], [0.0, 0.0, -1.0])
    kinds = [_arm("lab6").model.joints[i].shortname() for i in range(1, 7)]
    assert kinds == ["JointModelRZ"] + ["JointModelRY"] * 3 + ["JointModelRZ", "JointModelRY"]


@pytest.mark.parametrize("axis", [(0, 0, 1), (1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0),
                                  (0, 0, -1), (0.6, 0, 0.8), (0.6, 0, -0.8),
                                  (1e-9, 0, -1), (0.267, -0.534, 0.802), (-3, 2, 1e-3)])
def test_axis_rotation_takes_z_to_the_axis(axis):
    u = np.asarray(axis, float) / np.linalg.norm(axis)
    R = axis_rotation(u)
    if axis == (0, 0, 1):
        assert R is None
        return
    np.testing.assert_allclose(R @ [0.0, 0.0, 1.0], u, rtol=0, atol=1e-15)
    np.testing.assert_allclose(R.T @ R, np.eye(3), rtol=0, atol=1e-15)
    assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-15)
    if sorted(np.abs(axis)) == [0, 0, 1]:
        assert set(np.unique(R)) <= {-1.0, 0.0, 1.0}  # exact: a signed permutation


def test_revolute_z_constants_are_read_bit_for_bit():
    """Baxter's joints are all about +z: nothing is rotated, every number is the model's."""
    model = ArmDynamics("right").model
    c = ChainConstants.from_model(model)
    for i in range(1, model.njoints):
        assert np.array_equal(c.R0[i - 1], model.jointPlacements[i].rotation)
        assert np.array_equal(c.P[i - 1], model.jointPlacements[i].translation)
        assert np.array_equal(c.com[i - 1], model.inertias[i].lever)
        assert np.array_equal(c.inertia[i - 1], model.inertias[i].inertia)


def _samples(dyn, seed, M=40, T=3):
    rng = np.random.default_rng(seed)
    lo, hi = dyn.sampling_bounds()
    n = dyn.n
    q = rng.uniform(lo, hi, (M, n))
    v, a, tau = (rng.normal(0, 2, (M, n)) for _ in range(3))
    lanes = [rng.normal(size=(M, T, n)) for _ in range(3)]
    return q, v, a, tau, lanes


@pytest.mark.parametrize("name", ["lab6", "skew5"])
@pytest.mark.parametrize("armature", [False, True])
def test_kernels_equal_pinocchio_on_other_arms(name, armature):
    """ABA, RNEA and its tangents (computeRNEADerivatives) on an arm whose joints are
    about y, x, -z or no frame axis at all, with rotor armature and a tilted gravity."""
    base = _arm(name)
    model = base.model.copy()
    if armature:
        model.armature = np.linspace(0.01, 0.05, model.nv)
    model.gravity.linear = np.array([0.4, -1.1, -9.6])
    data = model.createData()
    q, v, a, tau, (dq, dv, da) = _samples(base, seed=len(name) + armature)
    assert _rel(CompiledABA(model)(q, v, tau), ref.aba(model, data, q, v, tau)) <= REL
    rnea = BatchedRNEA(model)
    values = rnea(q, v, a)
    assert _rel(values, ref.rnea(model, data, q, v, a)) <= REL
    tau2, dtau = rnea.with_tangents(q, v, a, dq, dv, da)
    assert np.array_equal(values, tau2)
    assert _rel(dtau, ref.rnea_tangents(model, data, q, v, a, dq, dv, da)) <= REL


@settings(max_examples=60)
@given(f=st.lists(st.floats(0.0, 1.0), min_size=15, max_size=15))
def test_aba_inverts_rnea_on_the_unaligned_arm(f):
    """qdd = ABA(q, qd, RNEA(q, qd, qdd)): the two compiled algorithms are each other's
    inverse on the canonicalized chain (a check that does not go through Pinocchio)."""
    dyn = _arm("skew5")
    f = np.asarray(f).reshape(3, 5)
    lo, hi = dyn.sampling_bounds()
    q = lo + f[0] * (hi - lo)
    v, a = 4 * f[1] - 2, 20 * f[2] - 10
    tau = BatchedRNEA(dyn.model)(q[None], v[None], a[None])
    np.testing.assert_allclose(CompiledABA(dyn.model)(q, v, tau[0]), a, rtol=0, atol=1e-9)


def test_prismatic_joint_is_refused_in_one_line_naming_it(tmp_path):
    text = LAB6.read_text().replace(
        '<joint name="elbow_joint" type="revolute">', '<joint name="elbow_joint" type="prismatic">')
    path = tmp_path / "slider.urdf"
    path.write_text(text)
    dyn = ArmDynamics(options=ModelOptions(urdf=path))
    with pytest.raises(ArmlabInputError, match="'elbow_joint' is prismatic") as err:
        ChainConstants.from_model(dyn.model)
    assert "\n" not in str(err.value)
    # the Pinocchio references still take it
    q, v, a, tau, _ = _samples(dyn, seed=0, M=2)
    assert np.all(np.isfinite(ref.aba(dyn.model, dyn.data, q, v, tau)))


def test_other_joint_types_and_trees_are_refused():
    with pytest.raises(ArmlabInputError, match="serial chain"):
        ChainConstants.from_model(ArmDynamics("both").model)
    with pytest.raises(ArmlabInputError, match="serial chain"):
        ChainConstants.from_model(pin.buildSampleModelHumanoidRandom())
    model = pin.Model()
    model.addJoint(0, pin.JointModelSpherical(), pin.SE3.Identity(), "ball")
    with pytest.raises(ArmlabInputError, match="'ball' is JointModelSpherical"):
        ChainConstants.from_model(model)
