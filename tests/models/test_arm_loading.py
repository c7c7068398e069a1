"""Any serial arm loads from its URDF: Baxter variants as Baxter, other arms as a chain,
and every bad file or name costs one line that names the file and the problem."""

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from armlab.errors import ArmlabInputError
from armlab.models.arm import load_arm
from armlab.models.baxter_urdf import MANUFACTURER_URDF, arm_joint_names
from armlab.models.dynamics import ArmDynamics
from armlab.models.options import ModelOptions
from armlab.models.plant import make_arm_plant
from armlab.verification.dynamics_check import verify_dynamics

LAB6 = Path(__file__).resolve().parents[2] / "examples" / "data" / "lab6.urdf"
DATA = Path(__file__).resolve().parents[1] / "data"


def baxter_variant(folder: Path) -> Path:
    """The manufacturer's Baxter (head, pedestal, sonar, screen, placeholder links) with
    an electric gripper on each hand (two prismatic fingers, one with no inertial) and
    a frame link without an inertial: what a lab's own Baxter URDF looks like."""
    root = ET.parse(MANUFACTURER_URDF).getroot()
    for side in ("right", "left"):
        for finger, y in (("l", 0.02), ("r", -0.02)):
            link = ET.SubElement(root, "link", {"name": f"{side}_gripper_{finger}_finger"})
            if finger == "l":
                inertial = ET.SubElement(link, "inertial")
                ET.SubElement(inertial, "origin", {"xyz": "0 0 0.03"})
                ET.SubElement(inertial, "mass", {"value": "0.02"})
                ET.SubElement(inertial, "inertia", {"ixx": "1e-5", "iyy": "1e-5",
                                                    "izz": "1e-6", "ixy": "0", "ixz": "0",
                                                    "iyz": "0"})
            joint = ET.SubElement(root, "joint", {"name": f"{side}_gripper_{finger}_finger_joint",
                                                  "type": "prismatic"})
            ET.SubElement(joint, "parent", {"link": f"{side}_gripper_base"})
            ET.SubElement(joint, "child", {"link": f"{side}_gripper_{finger}_finger"})
            ET.SubElement(joint, "origin", {"xyz": f"0 {y} 0.02"})
            ET.SubElement(joint, "axis", {"xyz": "0 1 0"})
            ET.SubElement(joint, "limit", {"lower": "0", "upper": "0.02", "effort": "20",
                                           "velocity": "5"})
        frame = ET.SubElement(root, "link", {"name": f"{side}_tool_frame"})
        del frame
        joint = ET.SubElement(root, "joint", {"name": f"{side}_tool_frame_joint",
                                              "type": "fixed"})
        ET.SubElement(joint, "parent", {"link": f"{side}_hand"})
        ET.SubElement(joint, "child", {"link": f"{side}_tool_frame"})
    path = folder / "baxter_electric_grippers.urdf"
    path.write_text(ET.tostring(root, encoding="unicode"))
    return path


@pytest.fixture(scope="module")
def variant(tmp_path_factory):
    return baxter_variant(tmp_path_factory.mktemp("variant"))


@pytest.mark.parametrize("arm", ["right", "left"])
def test_baxter_variant_loads_as_baxter_and_carries_its_gripper(variant, arm):
    options = ModelOptions(urdf=variant)
    chain = load_arm(arm, options)
    assert chain.preset == arm
    assert chain.joint_names == tuple(arm_joint_names(arm))
    assert chain.spring_joints == (f"{arm}_s1",)
    assert set(chain.locked) == {f"{arm}_gripper_l_finger_joint",
                                 f"{arm}_gripper_r_finger_joint"}
    shipped, dyn = ArmDynamics(arm), ArmDynamics(arm, options)
    # the finger (0.02 kg) and the manufacturer's placeholder links, which the shipped
    # model drops, ride on the arm; the torso-side links (pedestal, head) do not
    root = ET.parse(MANUFACTURER_URDF).getroot()
    skip = {f"{arm}_{s}" for s in ("arm_mount", "hand")} | set(chain.link_names)
    extra = sum(float(el.find("inertial/mass").get("value")) for el in root.findall("link")
                if el.get("name").startswith(f"{arm}_") and el.get("name") not in skip
                and "torso" not in el.get("name")
                and el.find("inertial") is not None)
    assert 0 < extra < 0.01
    assert dyn.total_mass() == pytest.approx(shipped.total_mass() + 0.02 + extra, abs=1e-12)
    plant = make_arm_plant(arm, options)
    assert plant.num_actuators() == 7 and plant.num_positions() == 7


def test_baxter_variant_verifies_three_ways(variant):
    r = verify_dynamics("right", ModelOptions(urdf=variant), samples=15, seed=1)
    assert max(r["max_rel_err_drake_vs_lagrange"], r["max_rel_err_drake_vs_pinocchio"],
               r["max_rel_err_lagrange_vs_pinocchio"]) <= 1e-9


def test_manufacturer_file_loads_as_a_variant():
    chain = load_arm("left", ModelOptions(urdf=MANUFACTURER_URDF))
    assert chain.preset == "left" and chain.end_effectors == ("left_gripper",)


def test_non_baxter_arm_loads_as_a_chain_with_defaults():
    chain = load_arm(options=ModelOptions(urdf=LAB6))
    assert chain.preset is None and chain.spring_joints == ()
    assert chain.base == "world_mount"
    assert chain.end_effectors == ("tool0",)  # through the fixed flange to the tool frame
    assert chain.n == 6
    dyn = ArmDynamics(options=ModelOptions(urdf=LAB6))
    assert dyn.spring is None
    model = pin.buildModelFromXML(LAB6.read_text())
    assert dyn.total_mass() == pytest.approx(
        sum(model.inertias[i].mass for i in range(1, model.njoints)), rel=1e-12)


DATA = Path(__file__).resolve().parents[1] / "data"
SLIDER_ARM = DATA / "slider_arm.urdf"


@pytest.mark.parametrize("options", [ModelOptions(urdf=LAB6),
                                     ModelOptions(urdf=SLIDER_ARM, base="base", tip="slide2"),
                                     ModelOptions(urdf=DATA / "pendulum.urdf"),
                                     ModelOptions(urdf=DATA / "virtual_link_arm.urdf")],
                         ids=["lab6", "prismatic-joints", "one-joint", "virtual-link"])
def test_non_baxter_arm_verifies_three_ways(options):
    r = verify_dynamics("right", options, samples=20, seed=2)
    worst = max(r["max_rel_err_drake_vs_lagrange"], r["max_rel_err_drake_vs_pinocchio"],
                r["max_rel_err_lagrange_vs_pinocchio"])
    assert worst <= 1e-9
    assert r["max_skew_residual_rel"] <= 1e-9


@pytest.mark.parametrize("base,tip,n", [("base_link", "forearm_link", 3),
                                        ("upper_arm_link", "tool0", 4),
                                        ("world_mount", "wrist_3_link", 6)])
def test_base_and_tip_choose_the_chain(base, tip, n):
    dyn = ArmDynamics(options=ModelOptions(urdf=LAB6, base=base, tip=tip))
    assert dyn.n == n
    assert np.all(np.linalg.eigvalsh(dyn.mass_matrix(np.zeros(n))) > 0)


def test_continuous_joint_is_unbounded(tmp_path):
    text = LAB6.read_text().replace(
        '<joint name="wrist_3_joint" type="revolute">', '<joint name="wrist_3_joint" '
        'type="continuous">')
    path = tmp_path / "cont.urdf"
    path.write_text(text)
    dyn = ArmDynamics(options=ModelOptions(urdf=path))
    assert dyn.upper[-1] == np.inf and dyn.lower[-1] == -np.inf
    lo, hi = dyn.sampling_bounds()
    assert (lo[-1], hi[-1]) == pytest.approx((-np.pi, np.pi))
    assert dyn.effort_limits[-1] == 28.0


def _edit(tmp_path, old, new, name="bad.urdf"):
    text = LAB6.read_text()
    assert old in text
    path = tmp_path / name
    path.write_text(text.replace(old, new))
    return path


BAD = [
    ("missing file", None, None, {}, "cannot read URDF"),
    ("not XML", "<robot", "<robot <<", {}, "not well-formed XML"),
    ("no such base", None, None, {"base": "nowhere"}, "no base link 'nowhere'"),
    ("no such tip", None, None, {"tip": "nowhere"}, "no tip link 'nowhere'"),
    ("tip not below base", None, None, {"base": "forearm_link", "tip": "shoulder_link"},
     "is not below link 'forearm_link'"),
    ("branching choice", '<link name="camera_link"/>',
     '<link name="camera_link"/><link name="probe"><inertial><mass value="0.1"/>'
     '<inertia ixx="1e-4" iyy="1e-4" izz="1e-4" ixy="0" ixz="0" iyz="0"/></inertial>'
     '</link><joint name="probe_joint" type="revolute"><parent link="camera_link"/>'
     '<child link="probe"/><axis xyz="1 0 0"/><limit lower="-1" upper="1" effort="1" '
     'velocity="1"/></joint>', {}, "2 chains below 'world_mount'"),
    ("floating joint", '<joint name="mount_joint" type="fixed">',
     '<joint name="mount_joint" type="floating">', {"tip": "tool0"}, "is floating"),
    ("joint without limits", '<limit lower="-3.1416" upper="3.1416" effort="150" '
     'velocity="3.15"/><dynamics damping="0.5"/></joint>\n  <joint name="elbow_joint"',
     '<dynamics damping="0.5"/></joint>\n  <joint name="elbow_joint"', {},
     "'shoulder_lift_joint' has no <limit>"),
    ("negative mass", '<mass value="8.393"/>', '<mass value="-8.393"/>', {},
     "'upper_arm_link' has mass -8.393"),
    ("non-positive-definite inertia", 'ixx="0.0002" ixy="0" ixz="0" iyy="0.0003"',
     'ixx="-0.0002" ixy="0" ixz="0" iyy="0.0003"', {}, "'flange' has an inertia that is "
     "not positive definite"),
    ("triangle inequality", 'ixx="0.0002" ixy="0" ixz="0" iyy="0.0003" iyz="0" izz="0.0002"',
     'ixx="0.0002" ixy="0" ixz="0" iyy="0.0009" iyz="0" izz="0.0002"', {},
     "triangle inequality"),
    ("two parents", '<link name="camera_link"/>\n',
     '<link name="camera_link"/>\n  <joint name="again" type="fixed"><parent '
     'link="base_link"/><child link="camera_link"/></joint>\n', {},
     "'camera_link' has two parent joints"),
    ("unknown joint type", '<joint name="elbow_joint" type="revolute">',
     '<joint name="elbow_joint" type="hinge">', {}, "type 'hinge'"),
    ("root not robot", '<robot name="lab6">', '<robotx name="lab6">', {}, None),
    ("massless end", '<link name="tool0"/>', '<link name="tool0"/><link name="spin"/>'
     '<joint name="spin_joint" type="revolute"><parent link="tool0"/><child link="spin"/>'
     '<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>',
     {}, "mass matrix is singular"),
]


@pytest.mark.parametrize("case,old,new,names,message", BAD, ids=[b[0] for b in BAD])
def test_bad_urdf_is_one_line_naming_file_and_problem(tmp_path, case, old, new, names,
                                                      message):
    if case == "missing file":
        path = tmp_path / "absent.urdf"
    elif case == "root not robot":
        path = tmp_path / "notrobot.urdf"
        path.write_text("<model name='x'><link name='a'/></model>")
        message = "root element <model>"
    elif old is None:
        path = LAB6
    else:
        path = _edit(tmp_path, old, new)
    with pytest.raises(ArmlabInputError) as info:
        ArmDynamics(options=ModelOptions(urdf=path, **names))
    text = str(info.value)
    assert "\n" not in text
    assert path.name in text
    assert message in text


@pytest.fixture(scope="module")
def hand_link_variant(tmp_path_factory):
    """The manufacturer's Baxter with its hands renamed ``<arm>_hand_link``, as in
    files that suffix every link name with ``_link``."""
    text = MANUFACTURER_URDF.read_text()
    for side in ("right", "left"):
        text = text.replace(f'"{side}_hand"', f'"{side}_hand_link"')
    path = tmp_path_factory.mktemp("hand_link") / "baxter_hand_link.urdf"
    path.write_text(text)
    return path


@pytest.mark.parametrize("arm,tip", [("right", "right_hand_link"), ("right", None),
                                     ("left", "left_hand_link"), ("left", None)])
def test_baxter_with_hand_link_names_loads_as_baxter(hand_link_variant, arm, tip):
    """``--tip <arm>_hand_link`` (or no tip) gives the same Baxter as the manufacturer's
    names: same joints, same moving mass, the hand's mass left out the same way."""
    from armlab.experiments.model import ModelConfig, describe_model

    options = ModelOptions(urdf=hand_link_variant, tip=tip)
    chain = load_arm(arm, options)
    assert chain.preset == arm and chain.hands == (f"{arm}_hand_link",)
    assert chain.end_effectors == (f"{arm}_gripper",)
    reference = ArmDynamics(arm, ModelOptions(urdf=MANUFACTURER_URDF))
    assert ArmDynamics(arm, options).total_mass() == pytest.approx(
        reference.total_mass(), rel=0, abs=1e-12)
    rec = describe_model(ModelConfig(arm, options)).to_json()
    assert rec["links"][-1]["name"] == f"{arm}_hand_link"


@pytest.mark.parametrize("urdf,label,dof", [(LAB6, "lab6", 6),
                                            (DATA / "zero_effort_arm.urdf",
                                             "zero_effort_arm", 2)])
def test_another_arm_json_says_what_it_is_and_no_baxter_spring(urdf, label, dof):
    from armlab.experiments.model import (
        ModelConfig,
        VerifyConfig,
        describe_model,
        verify_model,
    )

    options = ModelOptions(urdf=urdf)
    described = describe_model(ModelConfig("right", options)).to_json()
    verified = verify_model(VerifyConfig("right", options, samples=2)).to_json()
    for rec in (described, verified):
        assert rec["arm"] == label
        assert rec["chain"]["urdf"] == str(urdf) and rec["chain"]["dof"] == dof
        assert rec["chain"]["baxter"] is None and rec["chain"]["spring_joints"] == []
        assert "spring" not in rec and "hand" not in rec
    assert "spring" not in verified["model_options"]
    assert "hand" not in verified["model_options"]


def test_baxter_json_keeps_its_switches():
    from armlab.experiments.model import ModelConfig, describe_model

    rec = describe_model(ModelConfig("right")).to_json()
    assert rec["arm"] == "right" and rec["spring"] is True and rec["hand"] is False
    assert rec["chain"]["dof"] == 7 and rec["chain"]["spring_joints"] == ["right_s1"]
    chain = load_arm("right")
    assert chain.options_record(ModelOptions()) == ModelOptions().describe()
