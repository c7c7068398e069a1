"""``armlab bench dynamics``: cost of the model's terms through each library."""

from __future__ import annotations

import numpy as np

NAME = "dynamics"
HELP = "microseconds per call of M, C, G, inverse and forward dynamics (Pinocchio, Drake)"


OPTIONS = ()


def run() -> dict:
    from armlab.benchmarks import time_call
    from armlab.models.dynamics import ArmDynamics
    from armlab.models.plant import make_arm_plant

    dyn = ArmDynamics("right")
    rng = np.random.default_rng(0)
    q = rng.uniform(dyn.lower, dyn.upper)
    v = rng.uniform(-1, 1, 7)
    a = rng.uniform(-1, 1, 7)
    plant = make_arm_plant("right")
    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, q)
    plant.SetVelocities(ctx, v)
    us = {
        "pinocchio_mass_matrix_us": time_call(lambda: dyn.mass_matrix(q)),
        "pinocchio_coriolis_matrix_us": time_call(lambda: dyn.coriolis_matrix(q, v)),
        "pinocchio_gravity_us": time_call(lambda: dyn.gravity(q)),
        "pinocchio_inverse_dynamics_us": time_call(lambda: dyn.inverse_dynamics(q, v, a)),
        "pinocchio_forward_dynamics_us": time_call(lambda: dyn.forward_dynamics(q, v, a)),
        # Drake caches kinematics in the context: set q each call for a fair figure
        "drake_mass_matrix_us": time_call(lambda: (plant.SetPositions(ctx, q),
                                                   plant.CalcMassMatrix(ctx))),
        "drake_bias_term_us": time_call(lambda: (plant.SetPositions(ctx, q),
                                                 plant.CalcBiasTerm(ctx))),
    }
    return {k: 1e6 * t for k, t in us.items()}
