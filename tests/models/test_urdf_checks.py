"""The loader refuses what no model can be built from, one line naming the file, the
element and the value; and reads an effort or velocity limit of 0 as unspecified."""

from pathlib import Path

import numpy as np
import pytest

from armlab.errors import ArmlabInputError
from armlab.models.arm import load_arm
from armlab.models.dynamics import ArmDynamics
from armlab.models.options import ModelOptions
from armlab.models.plant import arm_indices, make_arm_plant
from armlab.models.urdf_checks import UNLIMITED

DATA = Path(__file__).resolve().parents[1] / "data"

BAD = [
    ("bad_nan_origin.urdf", None, ["joint 'elbow'", "xyz='0 nan 0.2'"]),
    ("bad_inf_origin.urdf", None, ["joint 'shoulder'", "rpy='0 inf 0'"]),
    ("bad_duplicate_joint.urdf", None, ["joint 'elbow' twice"]),
    ("bad_duplicate_link.urdf", None, ["link 'fore' twice"]),
    ("bad_negative_damping.urdf", None, ["joint 'elbow'", "damping='-0.5'"]),
    ("bad_mimic_on_chain.urdf", None, ["joint 'elbow' on the chain mimics", "'shoulder'"]),
    ("bad_mimic_off_chain.urdf", "fore", ["'finger_joint' mimics chain joint 'elbow'"]),
    ("bad_massless_inertia.urdf", None, ["link 'fore' has mass '0' kg", "ixx=0.004"]),
]


@pytest.mark.parametrize("name,tip,expected", BAD, ids=[b[0] for b in BAD])
def test_bad_file_is_one_line_naming_file_element_value(name, tip, expected):
    path = DATA / name
    with pytest.raises(ArmlabInputError) as err:
        load_arm("right", ModelOptions(urdf=path, tip=tip))
    message = str(err.value)
    assert "\n" not in message and str(path) in message, message
    for part in expected:
        assert part in message, message


@pytest.mark.parametrize("edit,expected", [
    (('<axis xyz="0 1 0"/>', '<axis xyz="0 0 0"/>'), "zero axis"),
    (('<axis xyz="0 1 0"/>', '<axis xyz="0 1"/>'), "xyz='0 1'"),
    (('effort="20"', 'effort="-20"'), "effort='-20'"),
    (('velocity="2"', 'velocity="nan"'), "velocity='nan'"),
    (('<origin xyz="0 0 0.1"/><mass value="1.2"/>', '<origin xyz="0 0 inf"/><mass value="1.2"/>'),
     "link 'upper' inertial <origin xyz='0 0 inf'>"),
])
def test_element_checks_name_the_value(tmp_path, edit, expected):
    text = (DATA / "bad_nan_origin.urdf").read_text().replace("0 nan 0.2", "0 0 0.2")
    assert edit[0] in text
    path = tmp_path / "arm.urdf"
    path.write_text(text.replace(edit[0], edit[1], 1))
    with pytest.raises(ArmlabInputError) as err:
        load_arm("right", ModelOptions(urdf=path))
    assert expected in str(err.value), str(err.value)


def test_the_clean_fixture_loads(tmp_path):
    """The bad fixtures are one edit away from a good arm: the checks refuse the edit,
    not the arm."""
    path = tmp_path / "arm.urdf"
    path.write_text((DATA / "bad_nan_origin.urdf").read_text().replace("0 nan 0.2", "0 0 0.2"))
    assert load_arm("right", ModelOptions(urdf=path)).joint_names == ("shoulder", "elbow")


def test_zero_effort_and_velocity_mean_unspecified():
    """Effort 0 / velocity 0 (a CAD exporter's "none given") become no limit: every
    joint keeps its actuator, in chain order, and the limits read as unlimited."""
    options = ModelOptions(urdf=DATA / "zero_effort_arm.urdf")
    chain = load_arm("right", options)
    plant = make_arm_plant("right", options)
    assert plant.num_actuators() == 2
    idx = arm_indices(plant, chain)
    np.testing.assert_array_equal(idx.actuator_indices, [0, 1])
    dyn = ArmDynamics("right", options)
    np.testing.assert_array_equal(dyn.effort_limits, [UNLIMITED, UNLIMITED])
    np.testing.assert_array_equal(dyn.velocity_limits, [UNLIMITED, UNLIMITED])
    assert chain.continuous == (True, False)
    # the revolute joint keeps its declared range
    np.testing.assert_allclose([dyn.lower[1], dyn.upper[1]], [-2.0, 2.0], rtol=0, atol=0)


def test_describe_reports_unspecified_limits_as_none():
    from armlab.experiments.model import ModelConfig, describe_model

    rec = describe_model(ModelConfig("right", ModelOptions(
        urdf=DATA / "zero_effort_arm.urdf"))).to_json()
    assert [j["effort_limit_nm"] for j in rec["joints"]] == [None, None]
    assert [j["velocity_limit_rad_s"] for j in rec["joints"]] == [None, None]


def test_nonzero_limits_are_kept_verbatim():
    dyn = ArmDynamics("right", ModelOptions(urdf=DATA / "slider_arm.urdf"))
    np.testing.assert_allclose(dyn.effort_limits, [80, 150, 40, 50], rtol=0, atol=0)
    np.testing.assert_allclose(dyn.velocity_limits, [2, 0.5, 2, 0.3], rtol=0, atol=0)


def test_many_locked_joints_are_carried_not_moved():
    """36 finger joints off the chain are locked at zero: 2 DOF, their mass carried."""
    options = ModelOptions(urdf=DATA / "many_locked_joints_arm.urdf", tip="fore")
    chain = load_arm("right", options)
    assert chain.n == 2 and len(chain.locked) == 36
    plant = make_arm_plant("right", options)
    assert plant.num_positions() == 2
    dyn = ArmDynamics("right", options)
    assert dyn.total_mass() == pytest.approx(1.2 + 0.8 + 0.4 + 36 * 0.01, abs=1e-12)


def test_a_root_link_named_world_is_drakes_world():
    """UR, xArm and Z1 files root at a link named 'world', which Drake's parser makes
    its world body: the chain loads from it, and (the mount only yaws) has the same
    M and G as the chain from the mounted link, in Drake and in Pinocchio."""
    from armlab.verification.dynamics_check import verify_dynamics

    path = DATA / "world_root_arm.urdf"
    from_world = ModelOptions(urdf=path)
    assert load_arm("right", from_world).base == "world"
    assert make_arm_plant("right", from_world).num_positions() == 2
    a = ArmDynamics("right", from_world)
    b = ArmDynamics("right", ModelOptions(urdf=path, base="base"))
    q = np.array([0.4, -0.7])
    np.testing.assert_allclose(a.mass_matrix(q), b.mass_matrix(q), rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(a.gravity(q), b.gravity(q), rtol=1e-12, atol=1e-12)
    r = verify_dynamics("right", from_world, samples=5)
    assert r["max_rel_err_drake_vs_pinocchio"] <= 1e-9
    assert r["max_rel_err_drake_vs_lagrange"] <= 1e-9


def test_a_drawn_visual_origin_is_checked_too(tmp_path):
    """Visuals are kept only for pictures and replays; there a NaN origin is refused,
    and without them it cannot matter."""
    text = (DATA / "bad_nan_origin.urdf").read_text().replace("0 nan 0.2", "0 0 0.2")
    text = text.replace('<link name="fore">', '<link name="fore"><visual><origin '
                        'xyz="0 0 nan"/><geometry><box size="0.1 0.1 0.1"/></geometry>'
                        '</visual>')
    path = tmp_path / "arm.urdf"
    path.write_text(text)
    assert load_arm("right", ModelOptions(urdf=path)).n == 2
    with pytest.raises(ArmlabInputError) as err:
        load_arm("right", ModelOptions(urdf=path), keep_visuals=True)
    assert "link 'fore' visual <origin xyz='0 0 nan'>" in str(err.value)


def test_a_mimic_among_locked_fingers_is_fine(tmp_path):
    """Panda's second finger mimics its first, both off the arm: both are locked at
    zero, which keeps a mimic relation without offset, so the file loads."""
    text = (DATA / "many_locked_joints_arm.urdf").read_text()
    old = '<joint name="finger0_1_joint" type="revolute">'
    assert old in text
    text = text.replace(old + "<parent", old + '<mimic joint="finger0_0_joint"/><parent')
    path = tmp_path / "arm.urdf"
    path.write_text(text)
    chain = load_arm("right", ModelOptions(urdf=path, tip="fore"))
    assert chain.n == 2 and "finger0_1_joint" in chain.locked
