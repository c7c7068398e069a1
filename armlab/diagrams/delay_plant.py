"""The plant side of the delayed loop (:mod:`armlab.diagrams.delay`): the arm with
what the world adds to it (payload, S1 spring, friction), its holding torque, and the
joint-angle noise of the measurement."""

from __future__ import annotations

import math

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import BasicVector, LeafSystem
from pydrake.systems.primitives import Adder, DiscreteTimeDelay

from armlab.controllers.local_loop import fastest_local_rate, substeps_for
from armlab.diagrams.pick_place_path import motion_of
from armlab.errors import ArmlabInputError
from armlab.models.arm import ArmChain
from armlab.models.options import ModelOptions
from armlab.models.payload import DEFAULT_RADIUS_M, Payload, add_payload_body
from armlab.models.plant import add_arm, add_s1_springs, arm_indices
from armlab.models.plant_effects import JointFriction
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


def add_plant(builder, cfg, chain: ArmChain, systems: dict):
    """The plant and everything the world adds to it: payload, S1 spring, friction (a
    :class:`~armlab.diagrams.delay_config.DelayConfig`'s switches)."""
    options = cfg.options.with_(damping=bool(cfg.options.damping or cfg.plant_damping))
    plant = builder.AddNamedSystem("plant", MultibodyPlant(cfg.plant_time_step))
    instance = add_arm(plant, cfg.arm, options, chain=chain)
    if cfg.payload_kg > 0:
        add_payload(plant, chain, float(cfg.payload_kg), instance)
    plant.Finalize()
    if not arm_indices(plant, chain).native_order:
        raise ArmlabInputError("the delay diagram takes one serial chain (not 'both')")
    systems["plant"] = plant
    state = plant.get_state_output_port()
    forces = []
    spring = add_s1_springs(builder, plant, chain, cfg.options, connect=False)
    if spring is not None:
        systems["s1_spring"] = spring
        forces.append(spring.get_output_port())
    if cfg.friction[0] > 0 or cfg.friction[1] > 0:
        fric = builder.AddNamedSystem("friction", JointFriction(chain.n, *cfg.friction))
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


def add_reference_line(builder, predictor, loop, steps: int, period: float,
                       systems: dict) -> None:
    """The predicted state P(t_k) sent with the torque computed from it: a line of
    ``steps`` (N) updates from the predictor's output to the local loop's
    ``reference``, so that P(t_k) reaches the robot on [t_k + D, t_k + D + Ts), with
    tau_k (the torque line takes N - 1 updates of the controller's held output, one
    period behind the predictor's direct output; :mod:`armlab.diagrams.delay`).
    Before the first arrival the line holds the rest state at q0 (set at
    initialisation, like the torque line)."""
    out = predictor.GetOutputPort("predicted_state")
    if steps > 0:
        line = builder.AddNamedSystem("reference_delay", DiscreteTimeDelay(
            period, steps, out.size()))
        builder.Connect(out, line.get_input_port())
        out = line.get_output_port()
        systems["reference_delay"] = line
    builder.Connect(out, loop.GetInputPort("reference"))


def stiff_substeps(cfg, remote, b_loc, path) -> tuple:
    """(roll-out substeps, observer-prior substeps): the configured ones, raised where
    the local damping makes the arm stiffer than the explicit schemes can step.

    The rate is the fastest mode of M^-1 B along the path on the remote model (the
    remote side knows B and its own model; :func:`fastest_local_rate`). heun2 takes
    Heun steps of two sub-periods, the observer's prior RK4 steps of one period; each
    gets the fewest sub-steps that keep rate x step within half its stability limit
    (:func:`substeps_for`). On Baxter (63 1/s) the configured numbers already do, so
    nothing changes; an arm with a light distal link (several hundred 1/s) gets more.
    Other roll-out methods keep what was asked for.
    """
    configured = cfg.predictor_substeps
    if cfg.local_damping <= 0 or not np.any(b_loc > 0):
        return configured, 1
    # the moving part only: the hold adds no pose, and the samples stay the path's
    rate = fastest_local_rate(remote, b_loc, motion_of(path))
    T = cfg.period
    method = cfg.predictor_method or "heun2"
    roll = configured  # None keeps the scheme's own default
    if method == "heun2" and (cfg.correction != "seed" or cfg.predictor == "rollout"):
        need = substeps_for(rate, 2.0 * T, "heun")
        roll = need if need > (configured or 1) else configured
    prior = substeps_for(rate, T, "rk4") if cfg.correction == "observer" else 1
    return roll, prior
