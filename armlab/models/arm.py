"""Which arm a model is: a URDF, a base link and a tip link, loaded once and checked.

Every model in armlab (Drake plant, Pinocchio dynamics, compiled kernels, the
Euler-Lagrange oracle) is built from the text of an :class:`ArmChain`, so they all
see one model. :func:`load_arm` resolves the user's choice:

* **Baxter presets** (the default): ``arm = "right" | "left" | "both"`` on the
  shipped, manufacturer-derived URDF (:mod:`armlab.models.baxter_urdf`), or on any
  Baxter URDF given as ``options.urdf`` that has the manufacturer's joint names
  (extra links, grippers, a pedestal, links without inertials are fine): the chain
  runs from ``base`` to ``<arm>_hand``. Baxter's switches apply: the hand link's mass
  (``options.hand``) and the S1 spring (2.3)-(2.4) on ``<arm>_s1``.
* **Any other serial arm**: ``options.urdf`` with ``options.base`` / ``options.tip``
  (defaults: the file's root link, and the end of its only chain of moving joints).
  No spring (it is Baxter's), every link's mass kept.

Bad files or names give one line naming the file and the problem
(:mod:`armlab.models.urdf_chain`).
"""

from __future__ import annotations

import functools
import math
import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from armlab.errors import ArmlabInputError
from armlab.models.baxter_urdf import ARMS, URDF_PATH, arm_joint_names
from armlab.models.options import ModelOptions
from armlab.models.urdf_chain import ChainText, extract_chains, read_urdf
from armlab.models.urdf_xml import parse_urdf_text

ARM_CHOICES = ("right", "left", "both")


@dataclass(frozen=True)
class ArmChain:
    """A loaded arm: the URDF text every model parses, and its names.

    Attributes:
        text: URDF XML of the chain(s), as Drake and Pinocchio read it.
        source: the file it came from.
        base: the link welded to the world.
        tips: the tip link of each chain.
        joint_names: the moving joints, base to tip (chains one after another).
        link_names: the child link of each moving joint.
        continuous: per joint, True for an unbounded (continuous) joint.
        prismatic: per joint, True for a prismatic joint.
        end_effectors: per chain, the frame a payload hangs from and IK aims
            (Baxter: the gripper endpoint ``<arm>_gripper`` where the file has it).
        hands: per Baxter arm, its hand link (``<arm>_hand``, or ``<arm>_hand_link``
            in files that suffix link names, or the tip the user named); empty for
            another arm.
        spring_joints: joints carrying the S1 spring (Baxter only, when on).
        preset: ``"right"``, ``"left"`` or ``"both"`` for a Baxter, else None.
        locked: movable joints off the chain, locked at zero.
        label: a short human name ("Baxter right arm", or the robot's name).
    """

    text: str
    source: str
    base: str
    tips: tuple[str, ...]
    joint_names: tuple[str, ...]
    link_names: tuple[str, ...]
    continuous: tuple[bool, ...]
    prismatic: tuple[bool, ...]
    end_effectors: tuple[str, ...]
    hands: tuple[str, ...]
    spring_joints: tuple[str, ...]
    preset: str | None
    locked: tuple[str, ...]
    label: str

    @property
    def n(self) -> int:
        return len(self.joint_names)

    @property
    def is_baxter(self) -> bool:
        return self.preset is not None

    @property
    def arms(self) -> tuple[str, ...]:
        """Baxter's arms in this chain (empty for another arm)."""
        if self.preset is None:
            return ()
        return ARMS if self.preset == "both" else (self.preset,)

    def describe(self) -> dict:
        """What the arm is: its file, base and tip links, DOF and joints; Baxter's
        preset, hands and spring joints (empty for another arm)."""
        return {"urdf": self.source, "base": self.base, "tip": list(self.tips),
                "dof": self.n, "end_effectors": list(self.end_effectors),
                "joints": list(self.joint_names), "baxter": self.preset,
                "hands": list(self.hands), "spring_joints": list(self.spring_joints),
                "locked_joints": list(self.locked), "label": self.label}

    def options_record(self, options: ModelOptions) -> dict:
        """``options.describe()`` as it applies to this arm: another arm than Baxter
        has no hand switch and no S1 spring, so the record lists neither."""
        record = options.describe()
        if not self.is_baxter:
            record.pop("hand")
            record.pop("spring")
        return record


def _baxter_arms(arm: str) -> tuple[str, ...]:
    if arm not in ARM_CHOICES:
        raise ArmlabInputError(f"unknown arm {arm!r}: expected one of "
                               f"{', '.join(map(repr, ARM_CHOICES))}")
    return ARMS if arm == "both" else (arm,)


def _has_joints(root: ET.Element, names) -> bool:
    have = {el.get("name") for el in root.findall("joint")}
    return all(n in have for n in names)


def _hand(links, arm: str, tip: str | None) -> str:
    """Baxter's hand link in a file: the manufacturer's ``<arm>_hand``, else
    ``<arm>_hand_link`` (files that suffix every link name with ``_link``), else the
    tip the chain ends at."""
    for name in (f"{arm}_hand", f"{arm}_hand_link"):
        if name in links:
            return name
    return tip or f"{arm}_hand"


def _gripper(links, arm: str, hand: str) -> str:
    """The gripper endpoint a payload hangs from: ``<arm>_gripper`` where the file has
    it, else the hand."""
    return f"{arm}_gripper" if f"{arm}_gripper" in links else hand


@functools.lru_cache(maxsize=64)
def _load(path: str, mtime: float, arm: str, base, tip, hand: bool,
          keep_visuals: bool) -> tuple[ChainText, str | None, tuple[str, ...],
                                       tuple[str, ...]]:
    root, label = read_urdf(path)
    arms = _baxter_arms(arm)
    baxter_guess = base is None and tip is None and _has_joints(
        root, [n for a in arms for n in arm_joint_names(a)])
    all_links = {el.get("name") for el in root.findall("link")}
    if baxter_guess:
        base, tips = "base", tuple(_hand(all_links, a, None) for a in arms)
    else:
        if arm == "both":
            raise ArmlabInputError(f"--arm both needs a Baxter URDF; {label!r} is read as "
                                   "one serial chain (give --base and --tip)")
        tips = None if tip is None else (tip,)
    chain = extract_chains(root, label, base, tips, keep_visuals=keep_visuals)
    preset = None
    for cand in ("right", "left"):
        if chain.joints == (tuple(arm_joint_names(cand)),):
            preset = cand
    if chain.joints == tuple(tuple(arm_joint_names(a)) for a in ARMS):
        preset = "both"
    if preset is None and baxter_guess:
        raise ArmlabInputError(f"URDF {label!r}: the chain from 'base' to {arm}_hand is "
                               f"{[list(c) for c in chain.joints]}, not Baxter's S0...W2")
    text = chain.text
    frames = {el.get("name") for el in parse_urdf_text(text, label).findall("link")}
    hands = ()
    if preset is not None:
        sides = ARMS if preset == "both" else (preset,)
        hands = tuple(_hand(frames, a, t) for a, t in zip(sides, chain.tips))
        effectors = tuple(_gripper(frames, a, h) for a, h in zip(sides, hands))
        if not hand:
            text = _strip_mass(text, hands)
    else:
        effectors = chain.tips
    return (ChainText(text, chain.source, chain.base, chain.tips, chain.joints,
                      chain.links, chain.continuous, chain.prismatic, chain.locked),
            preset, effectors, hands)


def _strip_mass(text: str, links) -> str:
    """The seed's Tables 2.3-2.4 stop at the wrist: leave the hand's mass out."""
    root = ET.fromstring(text)
    for name in links:
        link = root.find(f"link[@name='{name}']")
        if link is not None and link.find("inertial") is not None:
            link.remove(link.find("inertial"))
    return ET.tostring(root, encoding="unicode")


def load_arm(arm: str = "right", options: ModelOptions | None = None,
             keep_visuals: bool = False) -> ArmChain:
    """The arm named by ``arm`` and ``options`` (module docstring), cached per file
    version.

    Args:
        arm: Baxter preset ``"right"``, ``"left"`` or ``"both"``; ignored for a
            non-Baxter URDF.
        options: ``urdf``, ``base``, ``tip`` select the file and the chain; ``hand``
            and ``spring`` are Baxter's switches.
        keep_visuals: keep the links' ``<visual>`` geometry in the text.
    """
    options = options or ModelOptions()
    path = URDF_PATH if options.urdf is None else Path(options.urdf)
    try:
        mtime = os.stat(path).st_mtime_ns
    except OSError:
        mtime = -1.0  # read_urdf reports it
    chain, preset, effectors, hands = _load(str(path), mtime, arm, options.base, options.tip,
                                     bool(options.hand), keep_visuals)
    joints = tuple(j for c in chain.joints for j in c)
    springs = ()
    if preset is not None and options.spring is not None:
        springs = tuple(f"{a}_s1" for a in (ARMS if preset == "both" else (preset,)))
    if preset is not None:
        label = {"both": "Baxter, both arms"}.get(preset, f"Baxter {preset} arm")
    else:
        label = ET.fromstring(chain.text).get("name", "robot")
    return ArmChain(
        text=chain.text, source=chain.source, base=chain.base, tips=chain.tips,
        joint_names=joints,
        link_names=tuple(x for c in chain.links for x in c),
        continuous=tuple(x for c in chain.continuous for x in c),
        prismatic=tuple(x for c in chain.prismatic for x in c),
        end_effectors=tuple(effectors), hands=hands, spring_joints=springs, preset=preset,
        locked=chain.locked, label=label)


def sampling_bounds(lower, upper, continuous) -> tuple[np.ndarray, np.ndarray]:
    """Joint ranges for random sampling: an unbounded (continuous) joint on [-pi, pi]."""
    lo, hi = np.array(lower, float), np.array(upper, float)
    c = np.asarray(continuous, bool)
    lo[c], hi[c] = -math.pi, math.pi
    return lo, hi
