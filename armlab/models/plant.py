"""MultibodyPlants of an arm (a Baxter arm, both, or any serial chain) and the S1
spring's wiring.

Every plant is parsed from the text of :func:`armlab.models.arm.load_arm` through a
Drake package map (``package://armlab_models``), so it loads from any working
directory, and its base link is welded to the world. For Baxter that mounts each arm
exactly as on the torso (``*_torso_arm_mount``: 45 degrees yaw, 0.31 m off the centre
line); gravity acts along -z of the base frame. The plant has one actuator per moving
joint of the chain, in chain order, with the URDF's effort limit.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import DiagramBuilder

from armlab.errors import ArmlabInputError
from armlab.models.arm import ArmChain, load_arm
from armlab.models.baxter_urdf import PACKAGE_XML
from armlab.models.options import ModelOptions
from armlab.models.spring import S1Spring


def add_arm(plant: MultibodyPlant, arm: str = "right", options: ModelOptions | None = None,
            chain: ArmChain | None = None):
    """Add an arm to an unfinalized plant, its base welded to the world.

    Args:
        plant: a MultibodyPlant not yet finalized.
        arm: Baxter preset ``"right"``, ``"left"`` or ``"both"`` (ignored for another
            arm's URDF).
        options: modelling switches (URDF, base, tip, hand, damping, gravity); the
            spring is not a plant element, see :func:`add_s1_springs`.
        chain: an already loaded chain (default: ``load_arm(arm, options)``).

    Returns:
        The model instance of the robot.
    """
    options = options or ModelOptions()
    chain = chain or load_arm(arm, options)
    parser = Parser(plant)
    parser.package_map().AddPackageXml(str(PACKAGE_XML))
    (instance,) = parser.AddModelsFromString(chain.text, "urdf")
    if chain.base != "world":  # a URDF link named "world" is Drake's world body itself
        plant.WeldFrames(plant.world_frame(), plant.GetFrameByName(chain.base, instance))
    if not options.damping:
        for name in chain.joint_names:
            plant.GetJointByName(name, instance).set_default_damping(0.0)
    plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, -options.gravity])
    return instance


def make_arm_plant(arm: str = "right", options: ModelOptions | None = None,
                   time_step: float = 0.0) -> MultibodyPlant:
    """A finalized MultibodyPlant of the arm (Baxter: 7 DOF, or 14 for ``"both"``).

    The S1 spring is not part of the plant: add it with :func:`add_s1_springs` in a
    diagram, or use :class:`armlab.models.dynamics.ArmDynamics`, which includes it.
    """
    if not isinstance(time_step, (int, float)) or not np.isfinite(time_step) or time_step < 0:
        raise ArmlabInputError(f"time_step must be a finite number >= 0 s, got {time_step!r}")
    plant = MultibodyPlant(time_step)
    add_arm(plant, arm, options)
    plant.Finalize()
    return plant


@dataclass(frozen=True)
class ArmIndices:
    """Where the chain's joints sit in a plant's q, v and actuation vectors."""

    joint_names: tuple[str, ...]
    link_names: tuple[str, ...]
    position_indices: np.ndarray
    velocity_indices: np.ndarray
    actuator_indices: np.ndarray

    @property
    def native_order(self) -> bool:
        """True when q, v and u are all in the chain's order (one chain)."""
        ident = np.arange(len(self.joint_names))
        return bool(np.array_equal(self.position_indices, ident)
                    and np.array_equal(self.velocity_indices, ident)
                    and np.array_equal(self.actuator_indices, ident))


def arm_indices(plant: MultibodyPlant, chain: ArmChain) -> ArmIndices:
    """Indices of the chain's moving joints in ``plant``."""
    joints = [plant.GetJointByName(n) for n in chain.joint_names]
    act_of_joint = {plant.get_joint_actuator(i).joint().name(): k
                    for k, i in enumerate(plant.GetJointActuatorIndices())}
    return ArmIndices(
        joint_names=chain.joint_names,
        link_names=chain.link_names,
        position_indices=np.array([j.position_start() for j in joints]),
        velocity_indices=np.array([j.velocity_start() for j in joints]),
        actuator_indices=np.array([act_of_joint[n] for n in chain.joint_names]),
    )


def add_s1_springs(builder: DiagramBuilder, plant: MultibodyPlant, chain: ArmChain,
                   options: ModelOptions, name: str = "s1_spring", connect: bool = True):
    """Add the S1 spring(s) (2.3)-(2.4) and connect them to the plant.

    Wires ``plant.state -> spring`` and, with ``connect``, ``spring ->
    plant.applied_generalized_force`` (without it the caller sums the spring with
    other generalized forces). Returns the spring system, or None when the chain has
    no spring (not a Baxter, or ``options.spring`` is None).
    """
    if options.spring is None or not chain.spring_joints:
        return None
    joints = [plant.GetJointByName(j) for j in chain.spring_joints]
    spring = builder.AddNamedSystem(name, S1Spring(
        options.spring, plant.num_positions(), plant.num_velocities(),
        [j.position_start() for j in joints], [j.velocity_start() for j in joints]))
    builder.Connect(plant.get_state_output_port(), spring.get_input_port())
    if connect:
        builder.Connect(spring.get_output_port(),
                        plant.get_applied_generalized_force_input_port())
    return spring
