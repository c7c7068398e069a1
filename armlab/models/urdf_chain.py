"""A serial chain cut out of any URDF: from a base link to a tip link, checked.

Both Drake's parser and Pinocchio read the text this module writes, so they see one
model. What it keeps, and why:

* the links from ``base`` to ``tip`` and the joints between them, verbatim (origins,
  axes, limits, dynamics, inertials); fixed joints stay fixed joints, which Drake
  welds and Pinocchio merges into their parent body, so a fixed joint's child mass
  is carried by the link it hangs from;
* everything rigidly carried by the moving part of the chain (sensors, a gripper,
  a hand beyond the tip): movable joints off the chain (gripper fingers, say) are
  *locked at zero* (written as fixed joints), so their mass is carried, not dropped;
* nothing that is welded to the base (a pedestal, a head, the other arm): welded to
  the world, it cannot move the arm;
* one SimpleTransmission per moving joint of the chain, in chain order, so the
  plant's actuators are the chain's joints in order, whatever the file declared;
* no geometry by default (meshes need packages the dynamics do not), no Gazebo tags.

Checked, each as one line naming the file, the element and the value: a missing
file, text that is not XML or not a ``<robot>``, a link or joint name defined twice,
no such base or tip link, a tip that is not below the base, a link with two parents,
a floating or planar joint on the chain, a joint type the URDF standard does not
define, a chain with no moving joint, and every element check of
:mod:`armlab.models.urdf_checks` (non-finite origins and axes, missing or empty
limits, negative damping, masses and inertias, mimic joints). An effort or velocity
limit of 0 is read as unspecified (no limit), as explained there.

Continuous joints have no position limits: they are written as revolute joints with
the range +-:data:`CONTINUOUS_RANGE` (the URDF needs numbers), and :class:`ChainText`
flags them so that callers report an unbounded range and sample them on [-pi, pi].
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

from armlab.errors import ArmlabInputError
from armlab.models.urdf_xml import parse_urdf_text, transmission
from armlab.models.urdf_checks import (
    MOVING,
    UNLIMITED,
    check_joint_numbers,
    inertial_check,
    limit_check,
    mimic_check,
    visual_check,
    with_unspecified_limits,
)

#: Position range written for a continuous joint, rad (read back as unbounded).
CONTINUOUS_RANGE = 1e9
_URDF_TYPES = MOVING + ("fixed", "floating", "planar")


@dataclass(frozen=True)
class ChainText:
    """The URDF text of one or more chains sharing a base, and their names.

    Attributes:
        text: URDF XML that Drake and Pinocchio parse.
        source: the file it came from (for messages).
        base: the root link (welded to the world by the plant builders).
        tips: the tip link of each chain.
        joints: the moving joints of each chain, base to tip.
        links: the child link of each of those joints.
        continuous: per chain, which joints are continuous (unbounded).
        prismatic: per chain, which joints are prismatic.
        locked: movable joints off the chains, written as fixed (locked at zero).
    """

    text: str
    source: str
    base: str
    tips: tuple[str, ...]
    joints: tuple[tuple[str, ...], ...]
    links: tuple[tuple[str, ...], ...]
    continuous: tuple[tuple[bool, ...], ...]
    prismatic: tuple[tuple[bool, ...], ...]
    locked: tuple[str, ...]


def read_urdf(path: str | Path) -> tuple[ET.Element, str]:
    """(root element, source label) of a URDF file, or a one-line error."""
    path = Path(path)
    label = str(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise ArmlabInputError(f"cannot read URDF {label!r}: {exc.strerror}") from None
    except UnicodeDecodeError:
        raise ArmlabInputError(f"URDF {label!r} is not text (not XML)") from None
    return parse_urdf_text(text, label), label


class _Tree:
    """Links and joints of a URDF with the checks that make it a tree."""

    def __init__(self, root: ET.Element, label: str):
        self.label = label
        self.links: dict[str, ET.Element] = {}
        for el in root.findall("link"):
            name = el.get("name")
            if not name:
                raise ArmlabInputError(f"URDF {label!r} has a <link> without a name")
            if name in self.links:
                raise ArmlabInputError(f"URDF {label!r} defines link {name!r} twice")
            self.links[name] = el
        self.joints: dict[str, ET.Element] = {}
        self.parent_joint: dict[str, ET.Element] = {}
        self.children: dict[str, list[ET.Element]] = {}
        for el in root.findall("joint"):
            name = el.get("name") or "?"
            parent, child = el.find("parent"), el.find("child")
            if parent is None or child is None or not parent.get("link") \
                    or not child.get("link"):
                raise ArmlabInputError(f"URDF {label!r}: joint {name!r} lacks a parent or "
                                       "child link")
            jtype = el.get("type")
            if jtype not in _URDF_TYPES:
                raise ArmlabInputError(f"URDF {label!r}: joint {name!r} has type {jtype!r}, "
                                       f"not one of {', '.join(_URDF_TYPES)}")
            if name in self.joints:
                raise ArmlabInputError(f"URDF {label!r} defines joint {name!r} twice")
            c = child.get("link")
            for link in (parent.get("link"), c):
                if link not in self.links:
                    raise ArmlabInputError(f"URDF {label!r}: joint {name!r} names link "
                                           f"{link!r}, which the file does not define")
            if c in self.parent_joint:
                raise ArmlabInputError(
                    f"URDF {label!r}: link {c!r} has two parent joints "
                    f"({self.parent_joint[c].get('name')!r}, {name!r}): not a tree")
            self.joints[name] = el
            self.parent_joint[c] = el
            self.children.setdefault(parent.get("link"), []).append(el)

    def need_link(self, name: str, role: str) -> None:
        if name not in self.links:
            raise ArmlabInputError(f"URDF {self.label!r} has no {role} link {name!r}")

    def roots(self) -> list[str]:
        return [n for n in self.links if n not in self.parent_joint]

    def path(self, base: str, tip: str) -> list[ET.Element]:
        """Joints from base to tip, or a one-line error if tip is not below base."""
        out, link, seen = [], tip, set()
        while link != base:
            if link in seen:  # a cycle through parent links
                raise ArmlabInputError(f"URDF {self.label!r}: the links above {tip!r} form "
                                       "a loop: not a tree")
            seen.add(link)
            joint = self.parent_joint.get(link)
            if joint is None:
                raise ArmlabInputError(
                    f"URDF {self.label!r}: link {tip!r} is not below link {base!r}, so "
                    "they bound no serial chain (choose a base that is an ancestor of the "
                    "tip)")
            out.append(joint)
            link = joint.find("parent").get("link")
        return out[::-1]

    def subtree(self, link: str) -> list[str]:
        out, stack = [], [link]
        while stack:
            x = stack.pop()
            out.append(x)
            stack.extend(j.find("child").get("link") for j in self.children.get(x, []))
        return out

    def default_tip(self, base: str) -> str:
        """The end of the chain when every moving joint below ``base`` lies on one
        path: the last moving joint's child, followed on through a single line of
        fixed joints (a flange, a tool frame); otherwise a one-line error asking for
        the tip."""
        moving = [self.parent_joint[x] for x in self.subtree(base)
                  if x != base and self.parent_joint[x].get("type") in MOVING]
        ends = []
        for j in moving:
            child = j.find("child").get("link")
            if not any(self.parent_joint[x].get("type") in MOVING
                       for x in self.subtree(child) if x != child):
                ends.append(child)
        if len(ends) == 1 and all(j in self.path(base, ends[0]) for j in moving):
            tip = ends[0]
            # on through a single line of fixed joints (flange, tool frame)
            while len(self.children.get(tip, [])) == 1:
                tip = self.children[tip][0].find("child").get("link")
            return tip
        raise ArmlabInputError(
            f"URDF {self.label!r} has {len(ends)} chains below {base!r} (ending at "
            f"{', '.join(sorted(ends)[:6]) or 'no moving joint'}): name the tip link")


def _copy(el: ET.Element, drop: tuple[str, ...] = ()) -> ET.Element:
    out = ET.Element(el.tag, dict(el.attrib))
    out.text = el.text if el.text and el.text.strip() else None
    for child in el:
        if child.tag not in drop:
            out.append(_copy(child))
    return out


def _as_revolute(joint: ET.Element) -> ET.Element:
    """A continuous joint written as revolute with numeric limits (module docstring)."""
    out = _copy(joint, drop=("limit",))
    out.set("type", "revolute")
    old = joint.find("limit")
    attrs = {"lower": repr(-CONTINUOUS_RANGE), "upper": repr(CONTINUOUS_RANGE),
             "effort": repr(UNLIMITED), "velocity": repr(UNLIMITED)}
    if old is not None:
        # 0 is "unspecified" (armlab.models.urdf_checks): keep the unlimited default
        attrs.update({k: old.get(k) for k in ("effort", "velocity")
                      if old.get(k) and float(old.get(k)) > 0.0})
    ET.SubElement(out, "limit", attrs)
    return out


def _locked(joint: ET.Element) -> ET.Element:
    out = ET.Element("joint", {"name": joint.get("name"), "type": "fixed"})
    for tag in ("origin", "parent", "child"):
        el = joint.find(tag)
        if el is not None:
            out.append(_copy(el))
    return out


def _chain_paths(tree, label: str, base: str, tips) -> list:
    """The joint path from ``base`` to each tip, each checked and with a moving joint."""
    paths = []
    for tip in tips:
        tree.need_link(tip, "tip")
        path = tree.path(base, tip)
        for j in path:
            limit_check(j, label)
        if not any(j.get("type") in MOVING for j in path):
            raise ArmlabInputError(f"URDF {label!r}: no moving joint between {base!r} and "
                                   f"{tip!r}")
        paths.append(path)
    return paths


def _chain_robot(root, tree, label: str, keep_links, keep_joints, keep_visuals: bool,
                 strip_inertials) -> ET.Element:
    """The kept links (checked; visuals only when asked) and joints (continuous as
    revolute, fixed without motion elements), as a new ``<robot>``."""
    robot = ET.Element("robot", {"name": root.get("name", "robot")})
    drop = () if keep_visuals else ("visual", "collision")
    drop = drop + (("collision",) if keep_visuals else ())
    for name, el in tree.links.items():
        if name in keep_links:
            inertial_check(el, label)
            for visual in (el.findall("visual") if keep_visuals else ()):
                visual_check(visual, name, label)
            link = _copy(el, drop=drop + (("inertial",) if name in strip_inertials else ()))
            robot.append(link)
    for j in keep_joints:
        if j.get("type") == "continuous":
            robot.append(_as_revolute(j))
        elif j.get("type") == "fixed":
            robot.append(_copy(j, drop=("axis", "limit", "dynamics", "mimic",
                                        "safety_controller", "calibration")))
        else:
            robot.append(with_unspecified_limits(
                _copy(j, drop=("mimic", "safety_controller", "calibration"))))
    return robot


def extract_chains(root: ET.Element, label: str, base: str | None, tips,
                   keep_visuals: bool = False, strip_inertials=()) -> ChainText:
    """The chains from ``base`` to each of ``tips`` (module docstring), checked.

    Args:
        root: the parsed URDF (:func:`read_urdf`).
        label: the file's name, for messages.
        base: the base link (default: the URDF's root link).
        tips: tip links, one per chain (None: the only chain below the base).
        keep_visuals: keep ``<visual>`` elements (for pictures of the arm).
        strip_inertials: links whose mass is to be left out.
    """
    tree = _Tree(root, label)
    if base is None:
        roots = tree.roots()
        if len(roots) != 1:
            raise ArmlabInputError(f"URDF {label!r} has {len(roots)} root links; name the "
                                   "base link")
        base = roots[0]
    tree.need_link(base, "base")
    if tips is None or (not isinstance(tips, str) and None in tuple(tips)):
        tips = (tree.default_tip(base),)
    tips = (tips,) if isinstance(tips, str) else tuple(tips)
    paths = _chain_paths(tree, label, base, tips)
    on_path = {j.get("name") for p in paths for j in p}
    keep_links: set[str] = {base}
    keep_joints: list[ET.Element] = []
    locked: list[str] = []
    for path in paths:
        first = next(k for k, j in enumerate(path) if j.get("type") in MOVING)
        for j in path[:first]:
            keep_links.add(j.find("child").get("link"))
        carried = tree.subtree(path[first].find("child").get("link"))
        keep_links.update(carried)
    for name, j in tree.joints.items():
        child = j.find("child").get("link")
        if child not in keep_links or child == base:
            continue
        if name in on_path or j.get("type") == "fixed":
            keep_joints.append(j)
        else:
            keep_joints.append(_locked(j))
            locked.append(name)
    mimic_check([j for j in tree.joints.values() if j.find("child").get("link")
                 in keep_links], on_path, label)
    for j in keep_joints:
        check_joint_numbers(j, label)
    robot = _chain_robot(root, tree, label, keep_links, keep_joints, keep_visuals,
                         strip_inertials)
    moving = [[j for j in p if j.get("type") in MOVING] for p in paths]
    for chain in moving:
        for j in chain:
            robot.append(transmission(j.get("name"), f"{j.get('name')}_transmission",
                                        f"{j.get('name')}_motor"))
    return ChainText(
        text=ET.tostring(robot, encoding="unicode"), source=label, base=base, tips=tips,
        joints=tuple(tuple(j.get("name") for j in c) for c in moving),
        links=tuple(tuple(j.find("child").get("link") for j in c) for c in moving),
        continuous=tuple(tuple(j.get("type") == "continuous" for j in c) for c in moving),
        prismatic=tuple(tuple(j.get("type") == "prismatic" for j in c) for c in moving),
        locked=tuple(locked),
    )
