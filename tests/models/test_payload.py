"""The payload: physical checks (one line each) and its parameters against Drake."""

import numpy as np
import pytest
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import MultibodyForces

from armlab.errors import ArmlabInputError
from armlab.models.payload import Payload, add_payload_body, payload_parameters
from armlab.models.plant import add_arm as add_baxter
from armlab.models.regressor import arm_regressor


@pytest.mark.parametrize("kwargs,match", [
    (dict(mass=-0.1), "must be >= 0"),
    (dict(mass=float("nan")), "finite"),
    (dict(mass=50.0), "physical range"),
    (dict(mass=1.0, com=(0.0, 0.5, 0.0)), "outside the box"),
    (dict(mass=1.0, com=(0.0, 0.0)), "3 entries"),
    (dict(mass=1.0, inertia=np.diag([1e-3, 1e-3, -1e-3])), "positive definite"),
    (dict(mass=1.0, inertia=np.diag([1e-3, 1e-3, 5e-3])), "triangle"),
    (dict(mass=1.0, inertia=[[1e-3, 2e-4, 0], [0, 1e-3, 0], [0, 0, 1e-3]]), "symmetric"),
])
def test_bad_payload_is_one_line(kwargs, match):
    with pytest.raises(ArmlabInputError, match=match) as info:
        Payload(**kwargs)
    assert "\n" not in str(info.value)


@pytest.mark.parametrize("payload", [
    Payload(1.0),
    Payload(0.7, (0.02, -0.03, 0.08)),
    Payload(1.5, (0.0, 0.05, 0.1), [[2e-3, 1e-4, 0.0], [1e-4, 3e-3, 2e-4], [0.0, 2e-4, 2.5e-3]]),
])
def test_payload_parameters_match_drakes_plant(payload):
    reg, _ = arm_regressor()
    plant = MultibodyPlant(0.0)
    inst = add_baxter(plant)
    add_payload_body(plant, "right_gripper", payload, inst)
    plant.Finalize()
    j, pi = payload_parameters(reg.model, "right_gripper", payload)
    assert reg.model.names[j] == "right_w2"
    theta = reg.parameters_of()
    theta[10 * (j - 1):10 * j] += pi
    ctx = plant.CreateDefaultContext()
    for q, v, a in zip(*reg.random_states(20, seed=5)):
        plant.SetPositions(ctx, q)
        plant.SetVelocities(ctx, v)
        forces = MultibodyForces(plant)
        plant.CalcForceElementsContribution(ctx, forces)
        np.testing.assert_allclose(reg.torque(q, v, a) @ theta,
                                   plant.CalcInverseDynamics(ctx, a, forces), rtol=0, atol=1e-9)


def test_massless_payload_adds_no_body():
    plant = MultibodyPlant(0.0)
    inst = add_baxter(plant)
    assert add_payload_body(plant, "right_gripper", Payload(0.0), inst) is None
