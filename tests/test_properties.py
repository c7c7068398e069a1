"""Property tests of the estimators against independent ground truth (hypothesis).

* BaLSI's update with exact data (Z = G theta, G invertible) returns theta itself.
* The roll-out predictor with the exact model returns the true future state: the state
  that Drake's MultibodyPlant (with the S1 spring system) reaches D later under the
  same held inputs, integrated independently at tight accuracy.
"""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from armlab.controllers.balsi_update import LeastIncrementUpdater
from armlab.controllers.predictor import RolloutPredictor
from armlab.models.arm import load_arm
from armlab.models.dynamics import ArmDynamics
from armlab.models.options import ModelOptions
from armlab.models.plant import add_arm as add_baxter
from armlab.models.plant import add_s1_springs

LOWER = np.array([0.2, 0.03, 0.0, -9.0])
UPPER = np.array([25.0, 3.0, 9.0, 9.0])

unit = st.floats(0.0, 1.0)
vec4 = st.lists(unit, min_size=4, max_size=4)


@settings(max_examples=60)
@given(theta=vec4, theta0=vec4, eig=st.lists(st.floats(0.05, 5.0), min_size=4, max_size=4),
       rot=st.lists(st.floats(-1.0, 1.0), min_size=16, max_size=16))
def test_balsi_recovers_theta_exactly_from_exact_data(theta, theta0, eig, rot):
    theta = LOWER + np.array(theta) * (UPPER - LOWER)
    theta0 = LOWER + np.array(theta0) * (UPPER - LOWER)
    A = np.array(rot).reshape(4, 4) + 3.0 * np.eye(4)  # well away from singular
    Q, _ = np.linalg.qr(A)
    G = Q @ np.diag(eig) @ Q.T
    res = LeastIncrementUpdater(LOWER, UPPER, law="auto").update(G, G @ theta, theta0)
    np.testing.assert_allclose(res.theta, theta, rtol=0, atol=1e-6 * (1 + np.abs(theta).max()))


TS = 0.01
STEPS = 10
DYN = ArmDynamics("right")


def _drake_future(x0, inputs):
    builder = DiagramBuilder()
    plant = builder.AddNamedSystem("plant", MultibodyPlant(0.0))
    options = ModelOptions()
    add_baxter(plant, "right", options)
    plant.Finalize()
    add_s1_springs(builder, plant, load_arm("right", options), options)
    builder.ExportInput(plant.get_actuation_input_port(), "actuation")
    diagram = builder.Build()
    sim = Simulator(diagram)
    sim.get_mutable_integrator().set_target_accuracy(1e-12)
    ctx = sim.get_mutable_context()
    plant.SetPositionsAndVelocities(plant.GetMyMutableContextFromRoot(ctx), x0)
    port = diagram.get_input_port(0)
    for k, tau in enumerate(inputs):
        port.FixValue(ctx, tau)
        sim.AdvanceTo((k + 1) * TS)
    return plant.GetPositionsAndVelocities(plant.GetMyContextFromRoot(ctx))


@settings(max_examples=12)
@given(fq=st.lists(st.floats(0.2, 0.8), min_size=7, max_size=7),
       v=st.lists(st.floats(-0.5, 0.5), min_size=7, max_size=7),
       push=st.lists(st.floats(-1.0, 1.0), min_size=7 * STEPS, max_size=7 * STEPS))
def test_rollout_with_exact_model_is_the_true_future_state(fq, v, push):
    q = DYN.lower + np.array(fq) * (DYN.upper - DYN.lower)
    x0 = np.concatenate([q, v])
    # held inputs: the holding torque plus joint-space pushes of up to 1 rad/s^2
    M = DYN.mass_matrix(q)
    inputs = [DYN.gravity(q) + M @ np.array(push[7 * k:7 * k + 7]) for k in range(STEPS)]
    predicted = RolloutPredictor(DYN, TS, STEPS, substeps=8, method="rk4").predict(x0, inputs)
    truth = _drake_future(x0, inputs)
    np.testing.assert_allclose(predicted, truth, rtol=0, atol=1e-8)
