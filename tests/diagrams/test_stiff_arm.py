"""An arm whose local damping is stiff where its path crosses a coaxial pose: the
robust loop raises its predictor's sub-steps there instead of blowing up
(armlab.diagrams.delay_plant.stiff_substeps)."""

from pathlib import Path

import numpy as np
import pytest

from armlab.controllers.local_loop import fastest_local_rate, inertia_scaled_damping
from armlab.diagrams.delay_config import DelayConfig
from armlab.paths.pick_place import default_path
from armlab.experiments.delay_run import DelayRunConfig, run_delay
from armlab.models.dynamics import ArmDynamics
from armlab.models.options import ModelOptions

URDF = Path(__file__).resolve().parents[1] / "data" / "coaxial_shoulder_arm.urdf"


def test_the_fixture_is_stiff_where_its_shoulder_axes_align():
    dyn = ArmDynamics("right", ModelOptions(urdf=URDF))
    path = default_path(dyn)
    b = inertia_scaled_damping(dyn, path.start, 20.0)
    rate = fastest_local_rate(dyn, b, path)
    # the same maximum from the eigenvalues of M^-1 B themselves, on a finer grid
    brute = max(np.linalg.eigvals(np.linalg.solve(dyn.mass_matrix(path.q(t)), np.diag(b)))
                .real.max() for t in np.linspace(0.0, path.duration, 241))
    assert rate == pytest.approx(brute, rel=0.05)
    assert rate > 300.0  # > 1 / (5 ms): one heun2 step of the default 4 sub-steps is unstable


def test_robust_loop_on_the_stiff_arm_tracks():
    """Before the rule this loop's commanded torque became non-finite at 1.27 s."""
    cfg = DelayConfig.of(0.5, design="robust", options=ModelOptions(urdf=URDF))
    r = run_delay(DelayRunConfig(cfg, duration=2.5)).record
    # 2.5 s ends before the tail window [D + 3 s, end]: the run completes, unscored
    assert r["stop_reason"]["kind"] == "time_limit", r["divergence_reason"]
    assert r["predictor_scheme"]["substeps"] > 4 and r["predictor_scheme"]["prior_substeps"] > 1
    assert r["max_abs_error_since_arrival_rad"] < 0.1


WEAK = Path(__file__).resolve().parents[1] / "data" / "weak_arm.urdf"


def test_plant_clamps_actuation_at_the_effort_limits():
    """Why the generic path must fit the limits: Drake's continuous MultibodyPlant
    clamps its actuation input at the URDF's effort limits (twice the limit accelerates
    the arm exactly as the limit does)."""
    from pydrake.multibody.plant import MultibodyPlant

    from armlab.models.arm import load_arm
    from armlab.models.plant import add_arm

    opts = ModelOptions(urdf=WEAK)
    plant = MultibodyPlant(0.0)
    add_arm(plant, "right", opts, chain=load_arm("right", opts))
    plant.Finalize()
    ctx = plant.CreateDefaultContext()
    limit = plant.get_joint_actuator(plant.GetJointActuatorIndices()[1]).effort_limit()
    acc = []
    for u1 in (limit, 2.0 * limit):
        u = np.zeros(plant.num_actuators())
        u[1] = u1
        plant.get_actuation_input_port().FixValue(ctx, u)
        acc.append(plant.EvalTimeDerivatives(ctx).CopyToVector()[plant.num_positions():])
    np.testing.assert_allclose(acc[0], acc[1], rtol=0, atol=1e-12)


def test_generic_path_fits_the_effort_limits_and_the_weak_arm_tracks():
    """Centred in its ranges, the weak arm's path needs 1.37x its limits and the
    delay-free exact-model loop diverged; the path moved and shortened fits half the
    limits, and computed torque tracks it."""
    from armlab.paths.pick_place import (
        GENERIC_EFFORT_SHARE,
        _effort_use,
        joint_space_path,
    )

    dyn = ArmDynamics("right", ModelOptions(urdf=WEAK))
    path = joint_space_path(dyn)
    assert _effort_use(dyn, path) <= GENERIC_EFFORT_SHARE
    lo, hi = dyn.sampling_bounds()
    Q = path.sample_many(np.linspace(0.0, path.duration, 61))[0]
    assert np.all(Q >= lo - 1e-12) and np.all(Q <= hi + 1e-12)
    r = run_delay(DelayRunConfig(DelayConfig.of(0.0, "none", options=ModelOptions(urdf=WEAK)))).record
    assert r["status"] == "ok" and r["max_abs_error_whole_run_rad"] < 0.02
