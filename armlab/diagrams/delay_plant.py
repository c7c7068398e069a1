"""The plant side of the delayed loop (:mod:`armlab.diagrams.delay`): the arm with
what the world adds to it (payload, S1 spring, friction), its holding torque, and the
joint-angle noise of the measurement."""

from __future__ import annotations

import math

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import BasicVector, LeafSystem
from pydrake.systems.primitives import Adder

from armlab.errors import ArmlabInputError
from armlab.models.arm import ArmChain
from armlab.models.options import ModelOptions
from armlab.models.payload import DEFAULT_RADIUS_M, Payload, add_payload_body
from armlab.models.plant import add_arm, add_s1_springs, arm_indices
from armlab.models.plant_effects import JointFriction
from armlab.models.realistic_plant import rotor_inertias
from armlab.models.spring import spring_gravity_term


class JointMeasurementNoise(LeafSystem):
    """Measured [q; qd] = true + noise, drawn per control period (seeded).

    Joint angles get independent Gaussian noise n_k of std ``sigma`` rad, redrawn at
    each sample t_k and held. Baxter's joint velocities are differences of angle
    readings, so the velocity reading carries (n_k - n_{k-1}) / Ts on top of the true
    velocity (std sqrt(2) sigma / Ts). n_k comes from NumPy's generator seeded with
    (seed, k): the same seed gives the same bytes, whatever the simulation steps.

    Ports:
        state (input, 2n): the plant's state.
        measured_state (output, 2n): what the controller reads.
    """

    def __init__(self, n: int, sigma: float, period: float, seed: int = 0):
        super().__init__()
        if not math.isfinite(sigma) or sigma < 0:
            raise ArmlabInputError(f"noise must be a finite number >= 0 rad, got {sigma!r}")
        self._n, self._sigma, self._period, self._seed = n, float(sigma), period, int(seed)
        self.DeclareVectorInputPort("state", 2 * n)
        self.DeclareVectorOutputPort("measured_state", BasicVector(2 * n), self._calc)

    def angle_noise(self, k: int) -> np.ndarray:
        if k < 0 or self._sigma == 0.0:
            return np.zeros(self._n)
        return self._sigma * np.random.default_rng([self._seed, k]).standard_normal(self._n)

    def _calc(self, context, output):
        x = self.get_input_port(0).Eval(context)
        k = int(math.floor(context.get_time() / self._period + 1e-9))
        nk, nk1 = self.angle_noise(k), self.angle_noise(k - 1)
        output.SetFromVector(np.concatenate([x[:self._n] + nk,
                                             x[self._n:] + (nk - nk1) / self._period]))


#: Radius of the payload sphere, m (a small object held at the end effector).
PAYLOAD_RADIUS = DEFAULT_RADIUS_M


def add_payload(plant: MultibodyPlant, chain: ArmChain, mass: float, instance) -> None:
    """A solid sphere of :data:`PAYLOAD_RADIUS` centred on the chain's end effector
    (Baxter: the gripper endpoint), unknown to every model."""
    add_payload_body(plant, chain.end_effectors[0], Payload(float(mass)), instance)


def plant_holding_torque(plant, q0, chain: ArmChain, options: ModelOptions) -> np.ndarray:
    """Actuator torque that holds the plant (links, payload, S1 spring) at rest at q0."""
    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, q0)
    g = -plant.CalcGravityGeneralizedForces(ctx)  # tau_g is the force; G = -tau_g
    if options.spring is not None:
        for name in chain.spring_joints:
            j = plant.GetJointByName(name)
            g[j.velocity_start()] += spring_gravity_term(q0[j.position_start()],
                                                         options.spring)
    return g


def _add_rotor_inertia(plant: MultibodyPlant, part) -> None:
    """The actuators' reflected rotor inertia (gear ratio 1 with the reflected value:
    Drake adds rho^2 J to the mass matrix's diagonal either way)."""
    if part.rotor_inertia == 0.0:
        return
    actuators = [plant.get_joint_actuator(i) for i in plant.GetJointActuatorIndices()]
    inertia = rotor_inertias(part, [a.effort_limit() for a in actuators])
    for actuator, value in zip(actuators, inertia):
        actuator.set_default_gear_ratio(1.0)
        actuator.set_default_rotor_inertia(float(value))


def add_plant(builder, arm: str, model_options: ModelOptions, part, chain: ArmChain,
              systems: dict):
    """The plant and everything the world adds to it: payload, S1 spring, friction
    (``part``: a :class:`~armlab.models.realistic_plant.PlantConfig`; ``model_options``
    the seed's model the plant starts from)."""
    options = model_options.with_(damping=bool(model_options.damping or part.damping))
    plant = builder.AddNamedSystem("plant", MultibodyPlant(part.time_step))
    instance = add_arm(plant, arm, options, chain=chain)
    if part.payload_kg > 0:
        add_payload(plant, chain, float(part.payload_kg), instance)
    _add_rotor_inertia(plant, part)
    plant.Finalize()
    if not arm_indices(plant, chain).native_order:
        raise ArmlabInputError("the delay diagram takes one serial chain (not 'both')")
    systems["plant"] = plant
    state = plant.get_state_output_port()
    forces = []
    spring = add_s1_springs(builder, plant, chain, model_options, connect=False)
    if spring is not None:
        systems["s1_spring"] = spring
        forces.append(spring.get_output_port())
    if part.has_friction:
        fric = builder.AddNamedSystem("friction", JointFriction(
            chain.n, part.viscous, part.coulomb, part.coulomb_velocity))
        builder.Connect(state, fric.get_input_port())
        forces.append(fric.get_output_port())
        systems["friction"] = fric
    if len(forces) == 1:
        builder.Connect(forces[0], plant.get_applied_generalized_force_input_port())
    elif forces:
        add = builder.AddNamedSystem("generalized_forces", Adder(len(forces), chain.n))
        for i, f in enumerate(forces):
            builder.Connect(f, add.get_input_port(i))
        builder.Connect(add.get_output_port(), plant.get_applied_generalized_force_input_port())
    return plant
