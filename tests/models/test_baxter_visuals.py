"""The Baxter URDF's display geometry: manufacturer primitives, and no effect on dynamics."""

import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given
from hypothesis import strategies as st
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, MultibodyPlant
from pydrake.systems.framework import DiagramBuilder

from armlab.models import baxter_urdf as bu


def _strip(text: str, tags=("visual", "collision")) -> str:
    root = ET.fromstring(text)
    for link in root.iter("link"):
        for tag in tags:
            for el in link.findall(tag):
                link.remove(el)
    return ET.tostring(root, encoding="unicode")


def _drake(text: str, scene_graph: bool):
    builder = DiagramBuilder()
    if scene_graph:
        plant, _ = AddMultibodyPlantSceneGraph(builder, 0.0)
    else:
        plant = builder.AddSystem(MultibodyPlant(0.0))
    parser = Parser(plant)
    parser.package_map().AddPackageXml(str(bu.PACKAGE_XML))
    parser.AddModelsFromString(text, "urdf")
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("base"))
    plant.Finalize()
    diagram = builder.Build()
    return diagram, plant


SHIPPED = bu.URDF_PATH.read_text()


def test_every_arm_link_has_primitive_visuals_and_nothing_collides():
    root = ET.fromstring(SHIPPED)
    links = {el.get("name"): el for el in root.findall("link")}
    assert not list(root.iter("collision"))
    assert not list(root.iter("mesh"))
    for arm in bu.ARMS:
        for name in [f"{arm}_{s}" for s in bu.LINK_SUFFIXES] + [f"{arm}_hand", f"{arm}_gripper_base"]:
            visuals = links[name].findall("visual")
            assert visuals, name
            for v in visuals:
                (shape,) = v.find("geometry")
                assert shape.tag in ("cylinder", "box", "sphere"), (name, shape.tag)


def test_pinocchio_model_is_identical_with_and_without_visuals():
    a = pin.buildModelFromXML(SHIPPED)
    b = pin.buildModelFromXML(_strip(SHIPPED))
    assert (a.nq, a.nv, a.njoints, a.nframes) == (b.nq, b.nv, b.njoints, b.nframes)
    assert list(a.names) == list(b.names)
    for ia, ib in zip(a.inertias, b.inertias):
        np.testing.assert_array_equal(ia.toDynamicParameters(), ib.toDynamicParameters())
    for pa, pb in zip(a.jointPlacements, b.jointPlacements):
        np.testing.assert_array_equal(pa.homogeneous, pb.homogeneous)
    for fa, fb in zip(a.frames, b.frames):
        assert fa.name == fb.name
        np.testing.assert_array_equal(fa.placement.homogeneous, fb.placement.homogeneous)
    for attr in ("lowerPositionLimit", "upperPositionLimit", "velocityLimit",
                 "effortLimit", "damping", "friction"):
        np.testing.assert_array_equal(getattr(a, attr), getattr(b, attr))


@pytest.mark.parametrize("seed", [0, 1])
def test_drake_dynamics_are_identical_with_and_without_visuals(seed):
    """Visuals registered with a SceneGraph vs no geometry at all: same numbers, bit for bit."""
    (da, a), (db, b) = _drake(SHIPPED, True), _drake(_strip(SHIPPED), False)
    assert (a.num_bodies(), a.num_joints(), a.num_positions()) == (
        b.num_bodies(), b.num_joints(), b.num_positions())
    rng = np.random.default_rng(seed)
    q, v = rng.uniform(-1.5, 1.5, a.num_positions()), rng.uniform(-2, 2, a.num_velocities())
    out = []
    for diagram, plant in ((da, a), (db, b)):
        ctx = plant.GetMyContextFromRoot(diagram.CreateDefaultContext())
        plant.SetPositions(ctx, q)
        plant.SetVelocities(ctx, v)
        out.append((plant.CalcMassMatrix(ctx), plant.CalcBiasTerm(ctx),
                    plant.CalcGravityGeneralizedForces(ctx),
                    [plant.CalcSpatialInertia(ctx, plant.world_frame(), [i]).CopyToFullMatrix6()
                     for i in plant.GetBodyIndices(plant.GetModelInstanceByName("baxter"))]))
    for x, y in zip(out[0][:3], out[1][:3]):
        np.testing.assert_array_equal(x, y)
    for x, y in zip(out[0][3], out[1][3]):
        np.testing.assert_array_equal(x, y)


def _pose(el) -> RigidTransform:
    origin = el.find("origin")
    xyz = [0.0] * 3 if origin is None else [float(s) for s in origin.get("xyz", "0 0 0").split()]
    rpy = [0.0] * 3 if origin is None else [float(s) for s in origin.get("rpy", "0 0 0").split()]
    return RigidTransform(RollPitchYaw(rpy), xyz)


def test_visuals_sit_where_the_manufacturer_puts_its_primitives():
    """World pose of each shipped visual == the manufacturer's primitive on its own link.

    The manufacturer's file, stripped of geometry (its meshes are not distributed), is
    an independent kinematic tree that still has the dropped ``*_visual``, camera and
    range links: the fixed-joint composition of the derivation is checked against it.
    """
    theirs_text = bu.MANUFACTURER_URDF.read_text()
    theirs_links = {el.get("name"): el for el in ET.fromstring(theirs_text).findall("link")}
    (dt, t), (do, o) = _drake(_strip(theirs_text), False), _drake(_strip(SHIPPED, ()), False)
    rng = np.random.default_rng(3)
    ctx_t = t.GetMyContextFromRoot(dt.CreateDefaultContext())
    ctx_o = o.GetMyContextFromRoot(do.CreateDefaultContext())
    for arm in bu.ARMS:
        for j in bu.arm_joint_names(arm):
            qj = rng.uniform(-1.0, 1.0)
            t.GetJointByName(j).set_angle(ctx_t, qj)
            o.GetJointByName(j).set_angle(ctx_o, qj)
    checked = 0
    for link in ET.fromstring(SHIPPED).findall("link"):
        for visual in link.findall("visual"):
            source = visual.get("name")
            src = theirs_links.get(source)
            k = 0
            if src is None:  # "<link>_<k>": the k-th primitive of a link with several
                source, k = source.rsplit("_", 1)
                src, k = theirs_links[source], int(k)
            prims = [v for v in src.findall("visual") if v.find("geometry/mesh") is None] \
                or src.findall("collision")
            expected = t.GetFrameByName(source).CalcPoseInWorld(ctx_t) @ _pose(prims[k])
            got = o.GetFrameByName(link.get("name")).CalcPoseInWorld(ctx_o) @ _pose(visual)
            np.testing.assert_allclose(got.GetAsMatrix4(), expected.GetAsMatrix4(),
                                       rtol=0, atol=1e-9)
            shape, theirs = visual.find("geometry/*"), prims[k].find("geometry/*")
            assert (shape.tag, shape.attrib) == (theirs.tag, theirs.attrib), source
            checked += 1
    assert checked == 30


_angle = st.floats(-np.pi, np.pi, allow_nan=False)
_length = st.floats(-1.0, 1.0, allow_nan=False)


@given(st.lists(_angle, min_size=6, max_size=6), st.lists(_length, min_size=6, max_size=6),
       st.sampled_from([None, 0, 1]))
def test_composed_pose_matches_drake(angles, lengths, lock):
    if lock is not None:  # exercise the gimbal-lock branch (pitch = +-pi/2)
        angles[1] = (-1) ** lock * np.pi / 2
    fmt = " ".join
    outer = (fmt(repr(x) for x in lengths[:3]), fmt(repr(x) for x in angles[:3]))
    inner = (fmt(repr(x) for x in lengths[3:]), fmt(repr(x) for x in angles[3:]))
    xyz, rpy = bu._compose(outer, inner)
    expected = (RigidTransform(RollPitchYaw(angles[:3]), lengths[:3])
                @ RigidTransform(RollPitchYaw(angles[3:]), lengths[3:]))
    got = RigidTransform(RollPitchYaw([float(s) for s in rpy.split()]),
                         [float(s) for s in xyz.split()])
    np.testing.assert_allclose(got.GetAsMatrix4(), expected.GetAsMatrix4(), rtol=0, atol=1e-8)
