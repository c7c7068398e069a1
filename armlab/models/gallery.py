"""The arm gallery: every serial arm of the ``example-robot-data`` package (6.0.0) that
armlab is checked on, by its URDF, base link and tip link.

The package ships URDFs only (installed under ``cmeel.prefix/share`` by pip); armlab
finds it through the installed distribution's files (:func:`gallery_root`), so the
gallery needs ``pip install example-robot-data==6.0.0`` (the ``test`` extra has it).
Each entry names a chain the way a user would pass it to ``--urdf/--base/--tip``.
Refused chains (a mimic joint on the chain, an inertia that breaks the triangle
inequality) are not listed: the loader's one-line refusal is their test.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from armlab.errors import ArmlabInputError
from armlab.models.options import ModelOptions

#: The package and version the table below was read from.
PACKAGE = "example-robot-data"
VERSION = "6.0.0"
#: Where the URDFs lie inside the installed distribution.
ROBOTS = "cmeel.prefix/share/example-robot-data/robots"


@dataclass(frozen=True)
class GalleryArm:
    """One serial chain of the package.

    Attributes:
        name: a short name (``--arm-name`` of ``armlab arms``).
        robot: the robot it belongs to, as its makers call it.
        urdf: the URDF's path under :data:`ROBOTS`.
        base, tip: the chain's base and tip links (None: the loader's default).
    """

    name: str
    robot: str
    urdf: str
    base: str | None
    tip: str | None

    def options(self, root: Path | None = None) -> ModelOptions:
        """The :class:`~armlab.models.options.ModelOptions` of this chain."""
        return ModelOptions(urdf=(root or gallery_root()) / self.urdf, base=self.base,
                            tip=self.tip)

    def describe(self) -> dict:
        return {"name": self.name, "robot": self.robot, "urdf": self.urdf,
                "base": self.base, "tip": self.tip}


ARMS = (
    GalleryArm("ur3", "Universal Robots UR3", "ur_description/urdf/ur3_robot.urdf",
               "base_link", "tool0"),
    GalleryArm("ur5", "Universal Robots UR5", "ur_description/urdf/ur5_robot.urdf",
               "base_link", "tool0"),
    GalleryArm("ur10", "Universal Robots UR10", "ur_description/urdf/ur10_robot.urdf",
               "base_link", "tool0"),
    GalleryArm("panda", "Franka Emika Panda", "panda_description/urdf/panda.urdf",
               "panda_link0", "panda_link8"),
    GalleryArm("jaco2", "Kinova Jaco2 (j2s6s200)", "kinova_description/robots/kinova.urdf",
               "j2s6s200_link_base", "j2s6s200_end_effector"),
    GalleryArm("xarm7", "UFactory xArm7", "xarm_description/urdf/xarm7.urdf", "link_base",
               "link7"),
    GalleryArm("z1", "Unitree Z1", "z1_description/urdf/z1.urdf", None, None),
    GalleryArm("so100", "SO-100", "so_arm_description/urdf/so100.urdf", None, None),
    GalleryArm("so101", "SO-101", "so_arm_description/urdf/so101.urdf", None, None),
    GalleryArm("tiago", "PAL TIAGo", "tiago_description/robots/tiago.urdf",
               "torso_lift_link", "arm_7_link"),
    GalleryArm("tiago_pro", "PAL TIAGo Pro (left)", "tiago_pro_description/robots/tiago_pro.urdf",
               "torso_lift_link", "arm_left_7_link"),
    GalleryArm("talos_left", "PAL TALOS (left arm)", "talos_data/robots/talos_reduced.urdf",
               "torso_2_link", "arm_left_7_link"),
    GalleryArm("pr2_right", "Willow Garage PR2 (right arm)", "pr2_description/urdf/pr2.urdf",
               "torso_lift_link", "r_wrist_roll_link"),
    GalleryArm("icub_left", "iCub (left arm)", "icub_description/robots/icub_reduced.urdf",
               "chest", "l_hand"),
    GalleryArm("romeo_left", "Romeo (left arm)", "romeo_description/urdf/romeo_small.urdf",
               "torso", "l_gripper"),
    GalleryArm("g1_left", "Unitree G1 (left arm)",
               "g1_description/urdf/g1_29dof_rev_1_0.urdf", "torso_link", "left_rubber_hand"),
    GalleryArm("baxter_right", "Rethink Baxter (right arm)",
               "baxter_description/urdf/baxter.urdf", "base", "right_hand_link"),
)


def gallery_root() -> Path:
    """The installed package's robots folder.

    Raises:
        ArmlabInputError: the package is not installed (one line saying how).
    """
    from importlib.metadata import PackageNotFoundError, distribution

    try:
        dist = distribution(PACKAGE)
    except PackageNotFoundError:
        raise ArmlabInputError(f"the arm gallery needs {PACKAGE}: pip install "
                               f"{PACKAGE}=={VERSION} (or armlab's test extra)") from None
    root = Path(dist.locate_file(ROBOTS))
    if not root.is_dir():
        raise ArmlabInputError(f"{PACKAGE} {dist.version} has no {ROBOTS} folder")
    return root


def gallery_arm(name: str) -> GalleryArm:
    """The entry called ``name``, or a one-line error listing the names."""
    for arm in ARMS:
        if arm.name == name:
            return arm
    raise ArmlabInputError(f"unknown gallery arm {name!r}; choose from "
                           f"{', '.join(a.name for a in ARMS)}")
