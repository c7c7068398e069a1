"""The robot's momentum observer alone and in its local loop."""

import numpy as np
import pytest
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from armlab.controllers.local_loop import (
    LocalJointLoop,
    inertia_scaled_damping,
    robot_model,
)
from armlab.controllers.local_observer import LocalMomentumObserver
from armlab.paths.pick_place import PickPlacePath
from armlab.models.arm import load_arm
from armlab.models.dynamics import ArmDynamics
from armlab.models.options import ModelOptions
from armlab.models.plant import add_arm, add_s1_springs


def _arm_plant(options):
    """A builder holding the URDF arm's continuous plant and its S1 spring."""
    builder = DiagramBuilder()
    plant = builder.AddSystem(MultibodyPlant(0.0))
    chain = load_arm("right", options)
    add_arm(plant, "right", options, chain=chain)
    plant.Finalize()
    add_s1_springs(builder, plant, chain, options)
    return builder, plant


def _free_arm_with_observer(gain: float, d: np.ndarray):
    """The URDF arm (S1 spring as the model has it) under a constant joint torque ``d``
    and the observer on the exact model told the actuators apply nothing: all it does
    not know about is ``d``."""
    options = ModelOptions()
    builder, plant = _arm_plant(options)
    dyn = ArmDynamics("right", options)
    obs = builder.AddSystem(LocalMomentumObserver(dyn, gain))
    zero = builder.AddSystem(ConstantVectorSource(np.zeros(7)))
    ext = builder.AddSystem(ConstantVectorSource(d))
    # the S1 spring takes the generalized-force port: d enters as a joint torque the
    # observer is not told about
    builder.Connect(ext.get_output_port(), plant.get_actuation_input_port())
    builder.Connect(zero.get_output_port(), obs.GetInputPort("actuator_torque"))
    builder.Connect(plant.get_state_output_port(), obs.GetInputPort("state"))
    return builder.Build(), plant, obs, dyn


@pytest.mark.parametrize("gain", [20.0, 50.0])
@pytest.mark.parametrize("pattern", [np.linspace(1.0, -1.0, 7), np.array([0, 1, 0, -1, 0, 1, 1])])
def test_residual_converges_to_an_external_torque_at_the_first_order_rate(gain, pattern):
    """r' = K_I (d - r) whatever the arm does (De Luca and Mattone 2005): a constant
    joint torque d unknown to the observer, the arm falling and swinging freely from a
    moving start, r(0) = 0, so r(t) = d (1 - exp(-K_I t)). The plant is Drake's, the
    observer runs on Pinocchio's model of the same URDF. d gives each joint ~5 rad/s^2
    (5 x its own inertia) so the arm moves 0.1 rad, not spins. Tolerance 1e-4 of
    max |d|: the integrator's error at accuracy 1e-6 is ~1e-6 of it, while a wrong
    Coriolis term (C instead of C^T) is off by ~0.1 of it within 10 ms."""
    dyn = ArmDynamics("right")
    q0, v0 = PickPlacePath().q(2.0), np.linspace(-0.5, 0.5, 7)
    d = 5.0 * np.diag(dyn.mass_matrix(q0)) * pattern
    diagram, plant, obs, dyn = _free_arm_with_observer(gain, d)
    ctx = diagram.CreateDefaultContext()
    plant.SetPositionsAndVelocities(plant.GetMyMutableContextFromRoot(ctx), np.r_[q0, v0])
    # xi(0) = M(q0) v0: the observer converged before t = 0 on an arm without d
    obs.GetMyMutableContextFromRoot(ctx).SetContinuousState(dyn.mass_matrix(q0) @ v0)
    sim = Simulator(diagram, ctx)
    sim.get_mutable_integrator().set_target_accuracy(1e-6)
    worst, moved = 0.0, 0.0
    for t in (0.01, 0.03, 0.06, 0.1, 0.2):
        sim.AdvanceTo(t)
        root = sim.get_context()
        r = obs.get_output_port().Eval(obs.GetMyContextFromRoot(root))
        worst = max(worst, float(np.abs(r - d * (1.0 - np.exp(-gain * t))).max()))
        moved = max(moved, float(np.abs(plant.GetPositions(
            plant.GetMyContextFromRoot(root)) - q0).max()))
    assert 0.03 < moved < 1.0  # the arm moved: M(q) and C(q, v) changed along the way
    assert worst <= 1e-4 * np.abs(d).max()


@pytest.mark.parametrize("F", [0.1, -0.1])
def test_local_loop_with_the_observer_learns_its_own_gravity_error(F):
    """Arm at rest, no remote torque, local damping, the robot's model F off: the residual
    converges to the torque the model does not explain and the arm is held again."""
    options = ModelOptions()
    builder, plant = _arm_plant(options)
    rm = robot_model(ArmDynamics("right", options), F)
    b = inertia_scaled_damping(rm, PickPlacePath().start, 20.0)
    loop = builder.AddSystem(LocalJointLoop(rm, b, compensated=True))
    obs = builder.AddSystem(LocalMomentumObserver(rm, 100.0))
    zero = builder.AddSystem(ConstantVectorSource(np.zeros(7)))
    builder.Connect(zero.get_output_port(), loop.GetInputPort("torque"))
    builder.Connect(plant.get_state_output_port(), loop.GetInputPort("state"))
    builder.Connect(plant.get_state_output_port(), obs.GetInputPort("state"))
    builder.Connect(loop.get_output_port(), plant.get_actuation_input_port())
    builder.Connect(loop.get_output_port(), obs.GetInputPort("actuator_torque"))
    builder.Connect(obs.get_output_port(), loop.GetInputPort("compensation"))
    diagram = builder.Build()
    ctx = diagram.CreateDefaultContext()
    q0 = PickPlacePath().start
    plant.SetPositions(plant.GetMyMutableContextFromRoot(ctx), q0)
    sim = Simulator(diagram, ctx)
    sim.AdvanceTo(2.0)
    root = sim.get_context()
    q = plant.GetPositions(plant.GetMyContextFromRoot(root))
    r = obs.get_output_port().Eval(obs.GetMyContextFromRoot(root))
    dyn = ArmDynamics("right", options)
    np.testing.assert_allclose(r, rm.gravity(q) - dyn.gravity(q), rtol=0, atol=1e-4)
    assert np.abs(q - q0).max() < 0.05  # it sagged a little while r converged
    assert np.abs(plant.GetVelocities(plant.GetMyContextFromRoot(root))).max() < 1e-3
