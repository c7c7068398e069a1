"""The robot's momentum observer alone and in its local loop."""

import numpy as np
import pinocchio as pin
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
from armlab.diagrams.pick_place_path import PickPlacePath
from armlab.models.arm import load_arm
from armlab.models.dynamics import ArmDynamics
from armlab.models.options import ModelOptions
from armlab.models.plant import add_arm, add_s1_springs


def test_residual_and_its_state_derivative_are_the_momentum_observer():
    dyn = ArmDynamics("right")
    obs = LocalMomentumObserver(dyn, 50.0)
    ctx = obs.CreateDefaultContext()
    q, v = PickPlacePath().q(2.0), np.linspace(-0.3, 0.3, 7)
    tau = np.linspace(2.0, -2.0, 7)
    xi = np.linspace(0.01, -0.02, 7)
    obs.GetInputPort("state").FixValue(ctx, np.r_[q, v])
    obs.GetInputPort("actuator_torque").FixValue(ctx, tau)
    ctx.SetContinuousState(xi)
    r = obs.GetOutputPort("residual").Eval(ctx)
    np.testing.assert_allclose(r, 50.0 * (dyn.mass_matrix(q) @ v - xi), rtol=1e-12)
    deriv = obs.EvalTimeDerivatives(ctx).CopyToVector()
    C = pin.computeCoriolisMatrix(dyn.model, dyn.model.createData(), q, v)
    np.testing.assert_allclose(deriv, tau + C.T @ v - dyn.gravity(q) + r, rtol=1e-12,
                               atol=1e-12)


@pytest.mark.parametrize("F", [0.1, -0.1])
def test_local_loop_with_the_observer_learns_its_own_gravity_error(F):
    """Arm at rest, no remote torque, local damping, the robot's model F off: the residual
    converges to the torque the model does not explain and the arm is held again."""
    options = ModelOptions()
    builder = DiagramBuilder()
    plant = builder.AddSystem(MultibodyPlant(0.0))
    chain = load_arm("right", options)
    add_arm(plant, "right", options, chain=chain)
    plant.Finalize()
    add_s1_springs(builder, plant, chain, options)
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
