"""Builders of Baxter MultibodyPlants (one arm or both) and S1 spring wiring.

Every plant is parsed from the shipped URDF (``package://armlab_models/urdf/baxter.urdf``)
through a Drake package map, so it loads from any working directory. The robot's base
frame is welded to the world: the arm is mounted exactly as on the torso
(``*_torso_arm_mount``: 45 degrees yaw, 0.31 m off the centre line), with gravity along
-z of the base frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import DiagramBuilder

from armlab.errors import ArmlabInputError
from armlab.models.baxter_urdf import (
    ARMS,
    PACKAGE_XML,
    arm_joint_names,
    arm_link_names,
    check_arm,
    load_urdf_text,
)
from armlab.models.options import ModelOptions
from armlab.models.spring import S1Spring


def resolve_arms(arm: str) -> tuple[str, ...]:
    """``"right"``, ``"left"`` or ``"both"`` as a tuple of arm names."""
    if arm == "both":
        return ARMS
    return (check_arm(arm),)


def add_baxter(plant: MultibodyPlant, arm: str = "right",
               options: ModelOptions | None = None):
    """Add Baxter's arm(s) to an unfinalized plant, welded to the world.

    Args:
        plant: a MultibodyPlant not yet finalized.
        arm: ``"right"``, ``"left"`` or ``"both"``.
        options: modelling switches (hand, damping, gravity); the spring is not a
            plant element, see :func:`add_s1_springs`.

    Returns:
        The model instance of the robot.
    """
    options = options or ModelOptions()
    arms = resolve_arms(arm)
    parser = Parser(plant)
    parser.package_map().AddPackageXml(str(PACKAGE_XML))
    text = load_urdf_text(arms, hand=options.hand, path=options.urdf)
    (instance,) = parser.AddModelsFromString(text, "urdf")
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("base", instance))
    if not options.damping:
        for a in arms:
            for name in arm_joint_names(a):
                plant.GetJointByName(name, instance).set_default_damping(0.0)
    plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, -options.gravity])
    return instance


def make_baxter_plant(arm: str = "right", options: ModelOptions | None = None,
                      time_step: float = 0.0) -> MultibodyPlant:
    """A finalized MultibodyPlant of one Baxter arm (7 DOF) or both (14 DOF).

    The plant has one actuator per arm joint, with the manufacturer's effort limit.
    The S1 spring is not part of the plant: add it with :func:`add_s1_springs` in a
    diagram, or use :class:`armlab.models.dynamics.ArmDynamics`, which includes it.
    """
    if not isinstance(time_step, (int, float)) or not np.isfinite(time_step) or time_step < 0:
        raise ArmlabInputError(f"time_step must be a finite number >= 0 s, got {time_step!r}")
    plant = MultibodyPlant(time_step)
    add_baxter(plant, arm, options)
    plant.Finalize()
    return plant


@dataclass(frozen=True)
class ArmIndices:
    """Where one arm's joints sit in a plant's q, v and actuation vectors."""

    arm: str
    joint_names: tuple[str, ...]
    link_names: tuple[str, ...]
    position_indices: np.ndarray
    velocity_indices: np.ndarray
    actuator_indices: np.ndarray


def arm_indices(plant: MultibodyPlant, arm: str) -> ArmIndices:
    """Indices of ``arm``'s 7 joints (S0...W2) in ``plant``."""
    names = arm_joint_names(arm)
    joints = [plant.GetJointByName(n) for n in names]
    act_of_joint = {plant.get_joint_actuator(i).joint().name(): k
                    for k, i in enumerate(plant.GetJointActuatorIndices())}
    return ArmIndices(
        arm=arm,
        joint_names=tuple(names),
        link_names=tuple(arm_link_names(arm)),
        position_indices=np.array([j.position_start() for j in joints]),
        velocity_indices=np.array([j.velocity_start() for j in joints]),
        actuator_indices=np.array([act_of_joint[n] for n in names]),
    )


def add_s1_springs(builder: DiagramBuilder, plant: MultibodyPlant, arm: str,
                   options: ModelOptions, name: str = "s1_spring"):
    """Add the S1 spring(s) (2.3)-(2.4) and connect them to the plant.

    Wires ``plant.state -> spring -> plant.applied_generalized_force``. Returns the
    spring system, or None when ``options.spring`` is None.
    """
    if options.spring is None:
        return None
    arms = resolve_arms(arm)
    idx = [arm_indices(plant, a) for a in arms]
    s1 = [i.joint_names.index(f"{i.arm}_s1") for i in idx]
    spring = builder.AddNamedSystem(name, S1Spring(
        options.spring, plant.num_positions(), plant.num_velocities(),
        [i.position_indices[k] for i, k in zip(idx, s1)],
        [i.velocity_indices[k] for i, k in zip(idx, s1)],
    ))
    builder.Connect(plant.get_state_output_port(), spring.get_input_port())
    builder.Connect(spring.get_output_port(), plant.get_applied_generalized_force_input_port())
    return spring
