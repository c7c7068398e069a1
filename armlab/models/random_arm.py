"""Random, physically valid serial arms, one per index: the gallery's generated arms.

:func:`random_arm_urdf` writes the URDF of arm ``index`` from
``numpy.random.default_rng(index)`` alone (same index, same text, on every machine):

* 5-7 revolute joints; the first turns about the base's vertical, every other one
  about its link's z (roll) or y (pitch) axis, and a joint frame may be turned by
  +-90 degrees about x, so the axes are a random mix of parallel and orthogonal ones,
  as on real arms. No two adjacent joints lie on one line (:func:`_coaxial`; such a
  pair is redundant, the Jacobian short of a rank at every pose, and no arm is built
  so): where the draw makes one, the second joint turns about the other axis. With
  such pairs left in, the generated arms' slowest local-loop mode (eig of M^-1 B along
  the path) fell to 0.00-0.08 1/s against 0.5-7 1/s on the gallery's arms: the pair's
  common turn is heavy while each joint alone feels only the light relative twist.
* Link i is a solid cylinder along its z axis, length in [0.08, 0.45] m, radius in
  [0.03, 0.06] m, of an effective density :data:`DENSITY` (aluminium structure, motors
  and air): its mass, centre and inertia are the cylinder's, so every inertia is
  positive definite and meets the triangle inequality by construction. The next joint
  sits at the link's far end; the tool frame ``tool0`` at the last one's.
* Joint ranges: each side of zero a random 1.5-3.0 rad.
* Effort limits from the arm's own masses: :data:`EFFORT_MARGIN` x the largest
  gravity torque the joint can see (every link beyond it stretched horizontally:
  sum over links j >= i of m_j g times the distance from joint i to link j's
  centre along the chain), so the actuators can hold any pose with room for motion.
  Velocity limits 1.5-3.0 rad/s.

:class:`RandomArm` names the chain like a gallery entry (``random_<index>``) and writes
its file on demand (:meth:`RandomArm.options`).
"""

from __future__ import annotations

import math
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from armlab.errors import ArmlabInputError
from armlab.models.options import DEFAULT_GRAVITY, ModelOptions

#: Effective density of a link, kg/m^3: a solid aluminium cylinder (2700) is too heavy
#: for a hollow arm link, a plastic one (1200) too light once the motors are in; 1500
#: gives 0.5-8 kg links, the range of the gallery's real arms.
DENSITY = 1500.0
#: Effort limit over the largest static gravity torque a joint can see: 2, so holding
#: the worst pose takes at most half of the actuator (as the generic path's effort
#: share, armlab.paths.pick_place.GENERIC_EFFORT_SHARE, assumes).
EFFORT_MARGIN = 2.0
#: Prefix of the generated arms' names.
PREFIX = "random_"


def _f(x: float) -> str:
    return repr(round(float(x), 6))


def _cylinder(m: float, r: float, L: float) -> str:
    ixx = m * (3 * r * r + L * L) / 12.0
    izz = m * r * r / 2.0
    return (f'<inertial><origin xyz="0 0 {_f(L / 2)}"/><mass value="{_f(m)}"/>'
            f'<inertia ixx="{_f(ixx)}" ixy="0" ixz="0" iyy="{_f(ixx)}" iyz="0" '
            f'izz="{_f(izz)}"/></inertial>')


def _coaxial(prev: str, axis: str, turn: float) -> bool:
    """Whether a joint (``axis`` in its frame, turned by ``turn`` about x) lies on the
    line of the previous one: the previous joint turns about its link's centreline
    (z) and this one, at the link's far end, about that same line."""
    if prev != "0 0 1":
        return False
    a = np.array([float(c) for c in axis.split()])
    c, s = math.cos(turn), math.sin(turn)
    in_link = np.array([a[0], c * a[1] - s * a[2], s * a[1] + c * a[2]])
    return bool(abs(abs(in_link[2]) - 1.0) < 1e-9)


def _design(index: int) -> dict:
    """The random draws of arm ``index`` (every one from its own generator)."""
    rng = np.random.default_rng(index)
    n = int(rng.integers(5, 8))
    L = rng.uniform(0.08, 0.45, n)
    r = rng.uniform(0.03, 0.06, n)
    axis = rng.choice(["0 0 1", "0 1 0"], n)
    axis[0] = "0 0 1"
    turn = rng.choice([0.0, math.pi / 2, -math.pi / 2], n)
    turn[0] = 0.0
    for i in range(1, n):
        if _coaxial(axis[i - 1], axis[i], turn[i]):
            axis[i] = "0 1 0" if axis[i] == "0 0 1" else "0 0 1"
    lower, upper = -rng.uniform(1.5, 3.0, n), rng.uniform(1.5, 3.0, n)
    velocity = rng.uniform(1.5, 3.0, n)
    m = DENSITY * math.pi * r ** 2 * L
    return dict(n=n, L=L, r=r, axis=axis, turn=turn, lower=lower, upper=upper,
                velocity=velocity, m=m)


def _efforts(d: dict) -> np.ndarray:
    """EFFORT_MARGIN x the stretched-arm gravity torque bound of every joint."""
    L, m = d["L"], d["m"]
    reach = np.concatenate([[0.0], np.cumsum(L)])  # joint i sits at reach[i]
    centre = reach[:-1] + L / 2
    return np.array([EFFORT_MARGIN * DEFAULT_GRAVITY
                     * float(np.sum(m[i:] * (centre[i:] - reach[i])))
                     for i in range(d["n"])])


def random_arm_urdf(index: int) -> str:
    """The URDF text of generated arm ``index`` (module docstring)."""
    if isinstance(index, bool) or not isinstance(index, (int, np.integer)) or index < 0:
        raise ArmlabInputError(f"a random arm's index must be an integer >= 0, got {index!r}")
    d = _design(int(index))
    effort = _efforts(d)
    parts = [f'<robot name="{PREFIX}{index}">', '<link name="base_link"/>']
    for i in range(d["n"]):
        parts.append(f'<link name="link{i + 1}">{_cylinder(d["m"][i], d["r"][i], d["L"][i])}'
                     '</link>')
        z = 0.0 if i == 0 else d["L"][i - 1]
        parts.append(
            f'<joint name="joint{i + 1}" type="revolute">'
            f'<parent link="{"base_link" if i == 0 else f"link{i}"}"/>'
            f'<child link="link{i + 1}"/><origin xyz="0 0 {_f(z)}" '
            f'rpy="{_f(d["turn"][i])} 0 0"/><axis xyz="{d["axis"][i]}"/>'
            f'<limit lower="{_f(d["lower"][i])}" upper="{_f(d["upper"][i])}" '
            f'effort="{_f(effort[i])}" velocity="{_f(d["velocity"][i])}"/></joint>')
    parts.append('<link name="tool0"/>')
    parts.append(f'<joint name="tool_joint" type="fixed"><parent link="link{d["n"]}"/>'
                 f'<child link="tool0"/><origin xyz="0 0 {_f(d["L"][-1])}"/></joint>')
    parts.append("</robot>")
    return "\n".join(parts) + "\n"


@dataclass(frozen=True)
class RandomArm:
    """Generated arm ``index`` as a gallery entry (base ``base_link``, tip ``tool0``)."""

    index: int

    @property
    def name(self) -> str:
        return f"{PREFIX}{self.index}"

    robot = "generated (armlab.models.random_arm)"
    base = "base_link"
    tip = "tool0"

    @property
    def urdf(self) -> str:
        return f"{self.name}.urdf"

    def options(self, root: Path | None = None) -> ModelOptions:
        """Options of the chain, its URDF written under ``root`` (default: a folder in
        the system's temporary directory) unless already there with the same text."""
        folder = Path(root) if root is not None else \
            Path(tempfile.gettempdir()) / "armlab_random_arms"
        folder.mkdir(parents=True, exist_ok=True)
        path = folder / self.urdf
        text = random_arm_urdf(self.index)
        if not path.is_file() or path.read_text() != text:
            path.write_text(text)
        return ModelOptions(urdf=path, base=self.base, tip=self.tip)

    def describe(self) -> dict:
        return {"name": self.name, "robot": self.robot, "urdf": self.urdf,
                "base": self.base, "tip": self.tip, "seed": self.index}


def random_arm(name: str) -> RandomArm | None:
    """The generated arm called ``name`` (``random_<index>``), or None for another name."""
    if not name.startswith(PREFIX) or not name[len(PREFIX):].isdigit():
        return None
    return RandomArm(int(name[len(PREFIX):]))
