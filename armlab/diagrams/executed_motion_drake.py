"""The executed motion on Drake's MultibodyPlant: the reference for the compiled one.

::

    SCurveSource (2.9) --desired--> TrackingController (1 kHz, ZOH) --commanded-->
        [TorqueSaturation] --applied--> MultibodyPlant (+ payload body)
    plant.state -> S1Spring + JointFriction -> Adder -> applied_generalized_force
    plant.state -> VelocityNoise --measured--> [VelocityFilterSystem] --> TrackingController
                                 --measured--> EnergyMeter

The plant is the URDF parsed by Drake (joint damping as Drake's joint damping, the
payload a welded rigid body), friction and saturation are
:mod:`armlab.models.plant_effects`' LeafSystems, the S1 spring is
:class:`armlab.models.spring.S1Spring`: nothing is shared with the compiled path
(:class:`armlab.diagrams.executed_motion.ExecutedMotion`) but the law's model, the
S-curve, the noise draws and the drive's velocity filter (on a noisy plant, between
the sensor and the law, :class:`armlab.controllers.velocity_filter.VelocityFilterSystem`;
the meter reads the sensor itself, as the compiled loop logs it). Integration: Drake's
error-controlled integrators (default ``radau3``, implicit: the friction and damping
of the light wrist are stiff, see :mod:`armlab.models.kernels.friction_plant`), at
``accuracy``.
"""

from __future__ import annotations

from dataclasses import dataclass

import math

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import BasicVector, DiagramBuilder, LeafSystem
from pydrake.systems.primitives import Adder

from armlab.controllers.computed_torque import TrackingController
from armlab.controllers.velocity_filter import VelocityFilterSystem
from armlab.diagrams.built import BuiltDiagram
from armlab.diagrams.executed_motion import ExecutedMotion
from armlab.models.arm import load_arm
from armlab.models.payload import add_payload_body
from armlab.models.plant import add_arm, arm_indices
from armlab.models.plant_effects import JointFriction, TorqueSaturation
from armlab.models.spring import S1Spring
from armlab.optimization.trajectory import check_B


class SCurveSource(LeafSystem):
    """[q_des; qd_des; qdd_des] of the S-curve (2.9) at t (``SCurve.evaluate``).

    Ports: desired (output, 3n)."""

    def __init__(self, trajectory, B):
        super().__init__()
        self._tr, self._B = trajectory, np.asarray(B, float)
        n = self._B.size
        self.DeclareVectorOutputPort("desired", BasicVector(3 * n), self._calc,
                                     prerequisites_of_calc={self.time_ticket()})

    def _calc(self, context, output):
        s = self._tr.evaluate(np.array([context.get_time()]), self._B)
        output.SetFromVector(np.concatenate([s["q"][:, 0], s["qd"][:, 0], s["qdd"][:, 0]]))


class VelocityNoise(LeafSystem):
    """Measured [q; qd + w_k]: the true angles, the velocities plus the k-th row of a
    given noise array during [t_k, t_{k+1}) (zero rows past its end).

    Ports: state (input, 2n), measured_state (output, 2n)."""

    def __init__(self, n: int, period: float, noise):
        super().__init__()
        self._n, self._T = n, float(period)
        self._w = np.asarray(noise, float).reshape(-1, n)
        self.DeclareVectorInputPort("state", 2 * n)
        self.DeclareVectorOutputPort("measured_state", BasicVector(2 * n), self._calc,
                                     prerequisites_of_calc={self.all_input_ports_ticket(),
                                                            self.time_ticket()})

    def _calc(self, context, output):
        x = self.get_input_port(0).Eval(context).copy()
        k = int(math.floor(context.get_time() / self._T + 1e-9))
        if 0 <= k < self._w.shape[0]:
            x[self._n:] += self._w[k]
        output.SetFromVector(x)


class EnergyMeter(LeafSystem):
    """sum_k |tau_k qd_meas(t_k)| T (2.13), the same with the true qd, max |q_des - q|
    and the periods with a command beyond the limits.

    At each t_k the held torque on the input is still tau_{k-1} (Drake computes every
    discrete update from the state before any), so the meter adds the period that just
    ended, |tau_{k-1} qd(t_{k-1})| T, and stores qd(t_k); the ``energy`` outputs add
    the period in progress, so at t_K they are the sums over k = 0 ... K-1.

    Ports:
        applied_torque, commanded_torque (inputs, n); measured_state, state (2n);
        desired (3n). energy, true_energy, max_error (outputs, n), saturated_periods (1).
    """

    def __init__(self, n: int, period: float, limits):
        super().__init__()
        self._n, self._T, self._lim = n, float(period), np.asarray(limits, float)
        self._tau = self.DeclareVectorInputPort("applied_torque", n)
        self._cmd = self.DeclareVectorInputPort("commanded_torque", n)
        self._meas = self.DeclareVectorInputPort("measured_state", 2 * n)
        self._true = self.DeclareVectorInputPort("state", 2 * n)
        self._des = self.DeclareVectorInputPort("desired", 3 * n)
        # [E, qd_meas(t_{k-1}), E_true, qd(t_{k-1}), max error (n each), saturated periods]
        self._x = self.DeclareDiscreteState(BasicVector(np.zeros(5 * n + 1)))
        self.DeclarePeriodicDiscreteUpdateEvent(self._T, 0.0, self._update)
        every = {self.all_sources_ticket()}
        self.DeclareVectorOutputPort("energy", BasicVector(n),
                                     lambda c, o: o.SetFromVector(self._energy(c, 0)),
                                     prerequisites_of_calc=every)
        self.DeclareVectorOutputPort("true_energy", BasicVector(n),
                                     lambda c, o: o.SetFromVector(self._energy(c, 2)),
                                     prerequisites_of_calc=every)
        self.DeclareVectorOutputPort("max_error", BasicVector(n), self._calc_err,
                                     prerequisites_of_calc={self.xd_ticket()})
        self.DeclareVectorOutputPort("saturated_periods", BasicVector(1), self._calc_sat,
                                     prerequisites_of_calc=every)

    def _block(self, x, b):
        n = self._n
        return x[b * n:(b + 1) * n]

    def _energy(self, context, b):
        """Stored sum of block b (0: measured, 2: true) plus the period in progress."""
        x = context.get_discrete_state(self._x).value()
        return self._block(x, b) + np.abs(self._tau.Eval(context) * self._block(x, b + 1)) \
            * self._T

    def _over(self, context) -> float:
        return float(np.any(np.abs(self._cmd.Eval(context)) > self._lim))

    def _update(self, context, discrete_state):
        n = self._n
        x = context.get_discrete_state(self._x).value().copy()
        x[:n] = self._energy(context, 0)
        x[2 * n:3 * n] = self._energy(context, 2)
        x[5 * n] += self._over(context) if context.get_time() > 0 else 0.0
        x[n:2 * n] = self._meas.Eval(context)[n:]
        x[3 * n:4 * n] = self._true.Eval(context)[n:]
        e = np.abs(self._des.Eval(context)[:n] - self._true.Eval(context)[:n])
        x[4 * n:5 * n] = np.maximum(x[4 * n:5 * n], e)
        discrete_state.get_mutable_vector(self._x).SetFromVector(x)

    def _calc_err(self, context, output):
        output.SetFromVector(self._block(context.get_discrete_state(self._x).value(), 4))

    def _calc_sat(self, context, output):
        x = context.get_discrete_state(self._x).value()
        output.SetFromVector([x[5 * self._n] + self._over(context)])



@dataclass(frozen=True)
class ExecutedMotionHandles:
    """What an executed motion's run needs besides its systems: the S-curve's rates B
    of (2.9) and the start pose q0 (rad)."""

    B: np.ndarray
    q0: np.ndarray

def _add_joint_forces(builder, plant, chain, options, cfg, n: int, systems: dict) -> None:
    """The S1 spring and the joint friction, summed into the plant's applied
    generalized force."""
    state = plant.get_state_output_port()
    forces = []
    if options.spring is not None and chain.spring_joints:
        s1 = [plant.GetJointByName(j).position_start() for j in chain.spring_joints]
        spring = builder.AddNamedSystem("s1_spring", S1Spring(options.spring, n, n, s1, s1))
        builder.Connect(state, spring.get_input_port())
        forces.append(spring.get_output_port())
        systems["s1_spring"] = spring
    if cfg.has_friction:
        fric = builder.AddNamedSystem("friction", JointFriction(n, cfg.viscous, cfg.coulomb,
                                                                cfg.coulomb_velocity))
        builder.Connect(state, fric.get_input_port())
        forces.append(fric.get_output_port())
        systems["friction"] = fric
    if forces:
        add = builder.AddNamedSystem("generalized_forces", Adder(len(forces), n))
        for i, f in enumerate(forces):
            builder.Connect(f, add.get_input_port(i))
        builder.Connect(add.get_output_port(), plant.get_applied_generalized_force_input_port())


def make_executed_motion_diagram(motion: ExecutedMotion, B) -> BuiltDiagram:
    """The motion of B on the MultibodyPlant, with the plant, law and noise of ``motion``.

    Returns:
        A :class:`BuiltDiagram` with systems ``plant``, ``controller``, ``desired``,
        ``sensor``, ``meter`` and as configured ``s1_spring``, ``friction``,
        ``velocity_filter``, ``saturation``; ``set_initial`` puts the arm at rest at the S-curve's start.
    """
    B = check_B(B, bounded=False)
    cfg, n, T = motion.plant_config, motion.n, motion.tracking.period
    options = motion.options.with_(damping=bool(cfg.damping))
    chain = load_arm(motion.arm, options)
    builder = DiagramBuilder()
    plant = builder.AddNamedSystem("plant", MultibodyPlant(0.0))
    instance = add_arm(plant, motion.arm, options, chain=chain)
    add_payload_body(plant, chain.end_effectors[0], cfg.payload, instance)
    plant.Finalize()
    idx = arm_indices(plant, chain)
    if not idx.native_order:
        raise ValueError("the executed motion expects one arm in joint order")
    systems = {"plant": plant}
    state = plant.get_state_output_port()
    _add_joint_forces(builder, plant, chain, options, cfg, n, systems)
    desired = builder.AddNamedSystem("desired", SCurveSource(motion.trajectory, B))
    noise = motion.velocity_noise()
    sensor = builder.AddNamedSystem("sensor", VelocityNoise(n, T, noise))
    builder.Connect(state, sensor.get_input_port(0))
    ctrl = builder.AddNamedSystem("controller", TrackingController(
        motion.law, T, motion.z0, motion.holding_torque, motion.limits))
    read = sensor.get_output_port(0)
    if motion.velocity_filter is not None:
        filt = builder.AddNamedSystem("velocity_filter",
                                      VelocityFilterSystem(motion.velocity_filter, n))
        builder.Connect(read, filt.get_input_port(0))
        read = filt.get_output_port(0)
        systems["velocity_filter"] = filt
    builder.Connect(read, ctrl.GetInputPort("state"))
    builder.Connect(desired.get_output_port(0), ctrl.GetInputPort("desired"))
    applied = ctrl.GetOutputPort("commanded_torque")
    if cfg.saturate:
        sat = builder.AddNamedSystem("saturation", TorqueSaturation(motion.limits))
        builder.Connect(applied, sat.get_input_port())
        applied = sat.get_output_port()
        systems["saturation"] = sat
    builder.Connect(applied, plant.get_actuation_input_port())
    meter = builder.AddNamedSystem("meter", EnergyMeter(n, T, motion.limits))
    builder.Connect(applied, meter.GetInputPort("applied_torque"))
    builder.Connect(ctrl.GetOutputPort("commanded_torque"), meter.GetInputPort("commanded_torque"))
    builder.Connect(sensor.get_output_port(0), meter.GetInputPort("measured_state"))
    builder.Connect(state, meter.GetInputPort("state"))
    builder.Connect(desired.get_output_port(0), meter.GetInputPort("desired"))
    builder.ExportOutput(meter.GetOutputPort("energy"), "energy")
    builder.ExportOutput(state, "state")
    diagram = builder.Build()
    diagram.set_name("executed_motion")
    systems.update(controller=ctrl, desired=desired, sensor=sensor, meter=meter)
    q0 = motion.trajectory.D.copy()

    def set_initial(built, root):
        built.plant.SetPositions(built.plant.GetMyMutableContextFromRoot(root), q0)

    return BuiltDiagram(diagram, systems, {}, ExecutedMotionHandles(B, q0),
                        {"plant": cfg.describe(), "tracking": motion.tracking.describe()},
                        set_initial)
