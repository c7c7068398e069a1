"""Display-only URDF cleaning: meshes found or skipped, skeletons, ghosts; dynamics untouched."""

import warnings
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest
from pydrake.geometry import Role

from armlab.errors import ArmlabInputError
from armlab.models import visual_urdf as vu
from armlab.models.baxter_urdf import PACKAGE_XML, URDF_PATH
from armlab.models.two_link import TWO_LINK_URDF

_OBJ = "v 0 0 0\nv 0.2 0 0\nv 0 0.2 0\nv 0 0 0.2\nf 1 2 3\nf 1 2 4\nf 1 3 4\nf 2 3 4\n"


def _urdf(*meshes: str) -> str:
    visuals = "".join(f"<visual><geometry><mesh filename='{m}'/></geometry></visual>"
                      for m in meshes)
    return f"""<robot name='r'>
      <link name='base'><collision><geometry><mesh filename='package://nope/c.stl'/>
        </geometry></collision></link>
      <link name='l1'>{visuals}
        <inertial><origin xyz='0.3 0 0'/><mass value='1'/>
        <inertia ixx='0.01' iyy='0.01' izz='0.01' ixy='0' ixz='0' iyz='0'/></inertial></link>
      <joint name='j1' type='revolute'><parent link='base'/><child link='l1'/>
        <axis xyz='0 0 1'/><limit lower='-3' upper='3' effort='1' velocity='1'/></joint>
    </robot>"""


@pytest.mark.parametrize("missing", ["package://nope/m.obj", "meshes/absent.obj",
                                     "http://example.com/m.obj", "/no/such/dir/m.obj"])
def test_found_meshes_are_kept_and_missing_ones_skipped_with_a_warning(tmp_path, missing):
    (tmp_path / "meshes").mkdir()
    (tmp_path / "meshes" / "tri.obj").write_text(_OBJ)
    with pytest.warns(vu.MissingMeshWarning, match=missing.replace(".", r"\.")):
        text = vu.display_urdf(_urdf("meshes/tri.obj", missing), base_dir=tmp_path)
    root = ET.fromstring(text)
    assert not list(root.iter("collision"))
    (mesh,) = root.iter("mesh")
    assert mesh.get("filename") == (tmp_path / "meshes" / "tri.obj").resolve().as_uri()
    scene = vu.make_visual_scene(text)  # parses: the kept mesh resolves
    assert scene.scene_graph.model_inspector().NumGeometriesWithRole(Role.kIllustration) == 1


def test_relative_mesh_without_a_folder_is_skipped():
    with pytest.warns(vu.MissingMeshWarning):
        text = vu.display_urdf(_urdf("meshes/tri.obj"))
    assert "skeleton_" in text  # nothing left to show: the skeleton stands in


def test_model_without_visuals_gets_a_skeleton_to_each_child_and_com():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        text = vu.display_urdf(TWO_LINK_URDF.read_text())
    links = {el.get("name"): el for el in ET.fromstring(text).findall("link")}
    names = sorted(v.get("name") for v in links["link1"].findall("visual"))
    assert names == ["skeleton_com", "skeleton_joint2", "skeleton_mass"]
    rod = {v.get("name"): v for v in links["link1"].findall("visual")}["skeleton_joint2"]
    assert float(rod.find("geometry/cylinder").get("length")) == pytest.approx(1.0, abs=1e-12)


def test_baxter_visuals_are_kept_as_they_are():
    text = vu.display_urdf(URDF_PATH.read_text())
    assert "skeleton_" not in text
    assert len(list(ET.fromstring(text).iter("visual"))) == 30


def test_ghost_copy_is_one_translucent_colour_under_a_new_name():
    text = vu.display_urdf(URDF_PATH.read_text(), ghost_rgba=(0.1, 0.2, 0.3, 0.4), name="g")
    root = ET.fromstring(text)
    assert root.get("name") == "g"
    colours = {c.get("rgba") for c in root.iter("color")}
    assert colours == {"0.1 0.2 0.3 0.4"}


@pytest.mark.parametrize("ghost", [None, (0.3, 0.6, 1.0, 0.3)])
def test_display_text_has_the_same_dynamics(ghost):
    original = pin.buildModelFromXML(TWO_LINK_URDF.read_text())
    shown = pin.buildModelFromXML(vu.display_urdf(TWO_LINK_URDF.read_text(), ghost_rgba=ghost))
    for a, b in zip(original.inertias, shown.inertias):
        np.testing.assert_array_equal(a.toDynamicParameters(), b.toDynamicParameters())
    for a, b in zip(original.jointPlacements, shown.jointPlacements):
        np.testing.assert_array_equal(a.homogeneous, b.homogeneous)


def test_scene_with_ghost_has_two_welded_copies():
    scene = vu.make_visual_scene(URDF_PATH.read_text(), copies=2,
                                 package_xmls=(PACKAGE_XML,))
    assert len(scene.instances) == 2
    assert scene.plant.num_positions() == 28  # both arms, twice; bases welded
    inspector = scene.scene_graph.model_inspector()
    assert inspector.NumGeometriesWithRole(Role.kIllustration) == 60


@pytest.mark.parametrize("kwargs,match", [
    ({"copies": 3}, "copies must be 1 or 2"),
    ({"base_link": "nowhere"}, "no link 'nowhere'"),
])
def test_scene_bad_input(kwargs, match):
    with pytest.raises(ArmlabInputError, match=match):
        vu.make_visual_scene(TWO_LINK_URDF.read_text(), **kwargs)
