"""Display-only URDF text and a kinematic scene with illustration geometry.

Any URDF's own ``<visual>`` elements are shown; the Baxter's are the manufacturer's
primitives (see :mod:`armlab.models.baxter_urdf`). For display, the text is cleaned:

* ``<collision>`` elements go (nothing is simulated, so no proximity geometry is
  needed, and a missing collision mesh would otherwise stop Drake's parser);
* a visual whose mesh file cannot be found (an unknown ``package://``, a relative
  path with no folder to resolve it against, a missing file) is dropped with a
  :class:`MissingMeshWarning`, never an error: a replay without one part is still
  a replay;
* a model left with no visual at all (the two-link arm of Ch. 4, or one whose
  meshes are all missing) is drawn as a skeleton (:func:`_skeleton`): a rod from
  each link's frame to each child joint, and one to its centre of mass, with a
  ball there.

:func:`make_visual_scene` parses the cleaned text into a MultibodyPlant registered
with a SceneGraph, once per requested copy (the logged motion and, translucent, the
desired one), each base link welded to the world. The plant is only used for
kinematics; its dynamics are those of the same URDF text, unchanged.
"""

from __future__ import annotations

import warnings
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from urllib.parse import unquote, urlparse

import numpy as np
from pydrake.geometry import SceneGraph
from pydrake.math import RollPitchYaw, RotationMatrix
from pydrake.multibody.parsing import PackageMap, Parser
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, MultibodyPlant
from pydrake.multibody.tree import ModelInstanceIndex
from pydrake.systems.framework import Diagram, DiagramBuilder

from armlab.errors import ArmlabInputError
from armlab.models.urdf_xml import parse_urdf_text

#: Colour of the desired-motion "ghost": light blue, mostly transparent.
GHOST_RGBA = (0.35, 0.65, 1.0, 0.3)


#: The ghost's primitives are this much thicker, so that where it coincides with the
#: arm (good tracking) it shows as a shell around it instead of flickering through it.
GHOST_INFLATE = 1.04


def _inflate(visual: ET.Element, factor: float) -> None:
    shape = visual.find("geometry/*")
    if shape is None:
        return
    if shape.tag in ("cylinder", "sphere"):
        shape.set("radius", f"{float(shape.get('radius')) * factor:.9g}")
    elif shape.tag == "box":
        shape.set("size", " ".join(f"{float(v) * factor:.9g}" for v in shape.get("size").split()))
    elif shape.tag == "mesh":
        scale = [float(v) for v in shape.get("scale", "1 1 1").split()]
        shape.set("scale", " ".join(f"{v * factor:.9g}" for v in scale))


class MissingMeshWarning(UserWarning):
    """A visual was skipped because its mesh file cannot be found."""


def root_link(text: str) -> str:
    """Name of the URDF's root link: the one link that is no joint's child."""
    root = parse_urdf_text(text)
    children = {j.find("child").get("link") for j in root.iter("joint")
                if j.find("child") is not None}
    roots = [el.get("name") for el in root.findall("link") if el.get("name") not in children]
    if len(roots) != 1:
        raise ArmlabInputError(f"URDF has {len(roots)} root links {roots}: expected exactly one")
    return roots[0]


def _mesh_path(filename: str, base_dir: Path | None, packages: PackageMap) -> Path | None:
    url = urlparse(filename)
    if url.scheme in ("package", "model"):
        if not packages.Contains(url.netloc):
            return None
        return Path(packages.GetPath(url.netloc)) / unquote(url.path).lstrip("/")
    if url.scheme == "file":
        return Path(unquote(url.path))
    if url.scheme:
        return None
    path = Path(filename)
    if not path.is_absolute():
        if base_dir is None:
            return None
        path = Path(base_dir) / path
    return path


def package_map(package_xmls=()) -> PackageMap:
    """Drake's package map plus the given ``package.xml`` files."""
    packages = PackageMap()
    for xml in package_xmls:
        packages.AddPackageXml(str(xml))
    return packages


def display_urdf(text: str, *, base_dir: str | Path | None = None, package_xmls=(),
                 ghost_rgba: tuple | None = None, name: str | None = None) -> str:
    """URDF text ready for display (see the module docstring).

    Args:
        text: URDF text.
        base_dir: folder against which relative mesh paths resolve (the URDF's own).
        package_xmls: ``package.xml`` files for ``package://`` mesh URIs.
        ghost_rgba: if given, every visual gets this one colour (a translucent copy).
        name: a new ``<robot name>`` (distinct copies must have distinct names).

    Returns:
        The cleaned text; dynamics (links, joints, inertials) are untouched.
    """
    root = parse_urdf_text(text)
    packages = package_map(package_xmls)
    for link in root.iter("link"):
        for el in link.findall("collision"):
            link.remove(el)
        for visual in link.findall("visual"):
            mesh = visual.find("geometry/mesh")
            if mesh is not None:
                filename = mesh.get("filename", "")
                path = _mesh_path(filename, None if base_dir is None else Path(base_dir),
                                  packages)
                if path is None or not path.is_file():
                    warnings.warn(f"link {link.get('name')!r}: mesh {filename!r} not found; "
                                  "its visual is skipped", MissingMeshWarning, stacklevel=2)
                    link.remove(visual)
                    continue
                mesh.set("filename", path.resolve().as_uri())
    if not any(True for _ in root.iter("visual")):
        _skeleton(root)
    if ghost_rgba is not None:
        for visual in root.iter("visual"):
            _inflate(visual, GHOST_INFLATE)
            for material in visual.findall("material"):
                visual.remove(material)
            material = ET.SubElement(visual, "material", {"name": "armlab_ghost"})
            ET.SubElement(material, "color", {"rgba": " ".join(f"{c:g}" for c in ghost_rgba)})
        # top-level named materials would clash with the ghost's
        for material in root.findall("material"):
            root.remove(material)
    if name is not None:
        root.set("name", name)
    return ET.tostring(root, encoding="unicode")


#: Colour of the skeleton drawn for a model without visuals.
SKELETON_RGBA = (0.85, 0.45, 0.1, 1.0)


def _xyz(el: ET.Element | None) -> np.ndarray:
    origin = None if el is None else el.find("origin")
    if origin is None:
        return np.zeros(3)
    return np.array([float(v) for v in origin.get("xyz", "0 0 0").split()])


def _rod(link: ET.Element, tip: np.ndarray, radius: float, name: str) -> None:
    length = float(np.linalg.norm(tip))
    if length < 1e-9:
        return
    # A cylinder's axis is its z: turn z onto the rod, centre it half way.
    rpy = RollPitchYaw(RotationMatrix.MakeFromOneVector(tip / length, 2)).vector()
    visual = ET.SubElement(link, "visual", {"name": name})
    ET.SubElement(visual, "origin", {"xyz": " ".join(f"{v:.9g}" for v in tip / 2),
                                     "rpy": " ".join(f"{v:.9g}" for v in rpy)})
    ET.SubElement(ET.SubElement(visual, "geometry"), "cylinder",
                  {"length": f"{length:.9g}", "radius": f"{radius:.9g}"})
    _skeleton_material(visual)


def _skeleton_material(visual: ET.Element) -> None:
    material = ET.SubElement(visual, "material", {"name": "armlab_skeleton"})
    ET.SubElement(material, "color", {"rgba": " ".join(f"{c:g}" for c in SKELETON_RGBA)})


def _skeleton(root: ET.Element) -> None:
    """Rods from each link's frame to its child joints and its centre of mass."""
    links = {el.get("name"): el for el in root.findall("link")}
    rods: dict[str, list[tuple[str, np.ndarray]]] = {name: [] for name in links}
    for joint in root.findall("joint"):
        parent, child = joint.find("parent"), joint.find("child")
        if parent is not None and parent.get("link") in rods and child is not None:
            rods[parent.get("link")].append((joint.get("name"), _xyz(joint)))
    for name, link in links.items():
        inertial = link.find("inertial")
        if inertial is not None:
            rods[name].append(("com", _xyz(inertial)))
    lengths = [np.linalg.norm(tip) for r in rods.values() for _, tip in r]
    scale = max(lengths, default=0.0)
    if scale <= 0:
        return
    radius = 0.03 * scale
    for name, link in links.items():
        for label, tip in rods[name]:
            _rod(link, tip, radius, f"skeleton_{label}")
        inertial = link.find("inertial")
        if inertial is not None and float(inertial.find("mass").get("value", 0)) > 0:
            visual = ET.SubElement(link, "visual", {"name": "skeleton_mass"})
            ET.SubElement(visual, "origin", {"xyz": " ".join(f"{v:.9g}" for v in _xyz(inertial)),
                                             "rpy": "0 0 0"})
            ET.SubElement(ET.SubElement(visual, "geometry"), "sphere",
                          {"radius": f"{2 * radius:.9g}"})
            _skeleton_material(visual)


@dataclass
class VisualScene:
    """A kinematic plant with illustration geometry, one model instance per copy.

    Attributes:
        diagram: plant + scene graph (a visualizer may be added before building;
            see :func:`make_visual_scene`'s ``builder`` argument).
        plant: the finalized MultibodyPlant.
        scene_graph: its SceneGraph.
        instances: one model instance per copy, in the order asked.
    """

    diagram: Diagram
    plant: MultibodyPlant
    scene_graph: SceneGraph
    instances: list[ModelInstanceIndex]


def make_visual_scene(urdf_text: str, *, copies: int = 1, base_link: str | None = None,
                      base_dir: str | Path | None = None, package_xmls=(),
                      ghost_rgba: tuple = GHOST_RGBA, builder: DiagramBuilder | None = None,
                      add_systems=None) -> VisualScene:
    """Parse ``urdf_text`` for display, ``copies`` times, bases welded to the world.

    Copy 0 keeps the URDF's own colours; copies 1, 2, ... are ghosts in ``ghost_rgba``.

    Args:
        urdf_text: the URDF text (any serial arm, or the Baxter's).
        copies: how many instances (1 or 2: the logged motion and the desired one).
        base_link: link welded to the world; default the URDF's root link.
        base_dir, package_xmls: where mesh files are looked up (:func:`display_urdf`).
        ghost_rgba: colour of the copies after the first.
        builder: a DiagramBuilder to use (default: a new one).
        add_systems: optional callable ``(builder, plant, scene_graph)`` run before
            the diagram is built (e.g. to add a MeshcatVisualizer).
    """
    if copies not in (1, 2):
        raise ArmlabInputError(f"copies must be 1 or 2, got {copies!r}")
    base_link = root_link(urdf_text) if base_link is None else base_link
    builder = builder or DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 0.0)
    parser = Parser(plant)
    for xml in package_xmls:
        parser.package_map().AddPackageXml(str(xml))
    robot = parse_urdf_text(urdf_text).get("name") or "robot"
    instances = []
    for k in range(copies):
        with warnings.catch_warnings():
            if k > 0:  # the ghost misses the same meshes: say it once
                warnings.simplefilter("ignore", MissingMeshWarning)
            text = display_urdf(urdf_text, base_dir=base_dir, package_xmls=package_xmls,
                                ghost_rgba=None if k == 0 else ghost_rgba,
                                name=None if k == 0 else f"{robot}_ghost{k}")
        (instance,) = parser.AddModelsFromString(text, "urdf")
        if base_link != "world":  # a URDF link named "world" is Drake's world body
            if not plant.HasBodyNamed(base_link, instance):
                raise ArmlabInputError(f"URDF has no link {base_link!r} to weld to the world")
            plant.WeldFrames(plant.world_frame(),
                             plant.GetBodyByName(base_link, instance).body_frame())
        instances.append(instance)
    plant.Finalize()
    if add_systems is not None:
        add_systems(builder, plant, scene_graph)
    return VisualScene(builder.Build(), plant, scene_graph, instances)
