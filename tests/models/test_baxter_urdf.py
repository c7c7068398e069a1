"""The shipped URDF is the manufacturer's data, derived by code, and loads anywhere."""

import xml.etree.ElementTree as ET

import pytest

from armlab.errors import ArmlabInputError
from armlab.models import baxter_urdf as bu
from armlab.models.arm import load_arm
from armlab.models.options import ModelOptions


def test_shipped_urdf_is_exactly_the_derivation_of_the_manufacturer_file():
    derived = bu.derive_urdf(bu.MANUFACTURER_URDF.read_text())
    assert derived == bu.URDF_PATH.read_text()


def _by_name(root, tag):
    return {el.get("name"): el for el in root.findall(tag)}


@pytest.mark.parametrize("arm", bu.ARMS)
def test_joints_and_inertials_are_verbatim_manufacturer_values(arm):
    ours = ET.fromstring(bu.URDF_PATH.read_text())
    theirs = ET.fromstring(bu.MANUFACTURER_URDF.read_text())
    oj, tj = _by_name(ours, "joint"), _by_name(theirs, "joint")
    for name in bu.arm_joint_names(arm) + [f"{arm}_torso_arm_mount", f"{arm}_hand"]:
        for tag in ("origin", "axis", "limit", "dynamics", "parent", "child"):
            a, b = oj[name].find(tag), tj[name].find(tag)
            if oj[name].get("type") == "fixed" and tag in ("axis", "dynamics"):
                continue
            assert (a is None) == (b is None), (name, tag)
            if a is not None:
                assert a.attrib == b.attrib, (name, tag)
    ol, tl = _by_name(ours, "link"), _by_name(theirs, "link")
    for name in [f"{arm}_{s}" for s in bu.LINK_SUFFIXES] + [f"{arm}_hand"]:
        a, b = ol[name].find("inertial"), tl[name].find("inertial")
        for tag in ("origin", "mass", "inertia"):
            assert a.find(tag).attrib == b.find(tag).attrib, (name, tag)


def test_placeholder_masses_are_dropped_and_frames_kept():
    root = ET.fromstring(bu.URDF_PATH.read_text())
    links = _by_name(root, "link")
    for arm in bu.ARMS:
        for frame in ("arm_mount", "gripper_base", "gripper"):
            assert links[f"{arm}_{frame}"].find("inertial") is None
        assert f"{arm}_upper_elbow_visual" not in links
    assert len(root.findall("transmission")) == 14


@pytest.mark.parametrize("arm,expected", [("right", 7), ("left", 7), ("both", 14)])
def test_load_keeps_only_requested_arms(arm, expected):
    root = ET.fromstring(load_arm(arm).text)
    revolute = [j for j in root.findall("joint") if j.get("type") == "revolute"]
    assert len(revolute) == expected
    assert len(root.findall("transmission")) == expected


@pytest.mark.parametrize("hand,has_mass", [(False, False), (True, True)])
def test_hand_switch(hand, has_mass):
    root = ET.fromstring(load_arm("right", ModelOptions(hand=hand)).text)
    link = root.find("link[@name='right_hand']")
    assert (link.find("inertial") is not None) == has_mass


def test_missing_model_file_names_the_path(tmp_path):
    missing = tmp_path / "nope.urdf"
    with pytest.raises(ArmlabInputError, match="nope.urdf"):
        load_arm("right", ModelOptions(urdf=missing))


def test_malformed_model_file_is_reported(tmp_path):
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot><link name='x'></robot>")
    with pytest.raises(ArmlabInputError, match="not well-formed XML"):
        load_arm("right", ModelOptions(urdf=bad))


def test_model_file_without_a_chain_is_reported(tmp_path):
    other = tmp_path / "other.urdf"
    other.write_text("<robot name='r'><link name='base'/></robot>")
    with pytest.raises(ArmlabInputError, match="other.urdf.*0 chains"):
        load_arm("right", ModelOptions(urdf=other))


@pytest.mark.parametrize("arm", ["middle", "", "Right"])
def test_unknown_arm(arm):
    with pytest.raises(ArmlabInputError, match="unknown arm"):
        load_arm(arm)
