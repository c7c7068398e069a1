"""The executed-motion energy: against the model, against friction, against Drake's
MultibodyPlant, inside the ES diagram and the GA, with noise and when it diverges."""

import numpy as np
import pytest

from armlab.diagrams.executed_motion import (
    ExecutedEnergyBlock,
    ExecutedMotion,
    TrackingConfig,
    energy_batch_parallel,
)
from armlab.diagrams.executed_motion_drake import run_drake_motion
from armlab.diagrams.extremum_seeking import make_es_diagram, run_es
from armlab.errors import ArmlabInputError
from armlab.models.realistic_plant import PlantConfig
from armlab.optimization.energy import EnergyCost
from armlab.optimization.extremum_seeking import MapScales, es_design_for
from armlab.optimization.ga import run_ga_core
from armlab.optimization.plant_energy import FrictionAwareEnergyCost
from armlab.optimization.trajectory import B_MAX, B_MIN, normalize, seed_trajectory

#: the seed model's optimum (SNOPT, rounded) and a slow mid-box motion
B_FAST = np.array([0.0068, 0.0069, 0.1372, 0.0069, 0.1383, 0.0531, 0.0225])
B_MID = np.sqrt(B_MIN * B_MAX)
IDEAL = PlantConfig(damping=False)
FRICTION = PlantConfig(viscous=0.5, coulomb=0.3)


@pytest.fixture(scope="module")
def model():
    return EnergyCost()


@pytest.fixture(scope="module")
def ideal():
    return ExecutedMotion(IDEAL)


@pytest.mark.parametrize("B", [seed_trajectory().B, B_FAST, B_MID], ids=["nominal", "fast", "mid"])
def test_frictionless_plant_measures_the_model_energy(ideal, model, B):
    """No friction, no damping, near-perfect tracking: the robot measures E(B) of (2.20)
    (the servo-rate sum against the 100 Hz one, and the ZOH: 6e-5 measured)."""
    r = ideal.run(B)
    assert r.status == "ok" and not r.saturated
    assert r.tracking_max_abs_error_rad < 1e-5
    assert r.energy_J == pytest.approx(model.energy(B), rel=2e-4)
    assert r.true_energy_J == r.energy_J  # no noise: the meter reads the true velocity


@pytest.mark.parametrize("B", [seed_trajectory().B, B_FAST], ids=["nominal", "fast"])
def test_friction_and_damping_raise_the_energy(ideal, B):
    levels = [ideal.run(B).energy_J]
    for cfg in (PlantConfig(), PlantConfig(viscous=0.2, coulomb=0.1), FRICTION,
                PlantConfig(viscous=1.0, coulomb=0.6)):
        levels.append(ExecutedMotion(cfg).run(B).energy_J)
    assert all(b > a for a, b in zip(levels, levels[1:])), levels
    # a payload is more weight to carry
    assert ExecutedMotion(PlantConfig(viscous=0.5, coulomb=0.3, payload_kg=1.0)).energy(B) \
        > levels[3] + 5.0


@pytest.mark.parametrize("cfg", [FRICTION, PlantConfig(viscous=0.1, coulomb=0.05, payload_kg=1.0)],
                         ids=["friction", "light-friction-payload"])
def test_friction_aware_model_is_what_the_plant_measures(cfg):
    """The oracle's model energy (perfect tracking assumed) against the executed one:
    the law tracks well enough that they agree to 3e-4 (measured <= 2e-4)."""
    motion = ExecutedMotion(cfg)
    oracle = FrictionAwareEnergyCost.of_plant(motion.plant)
    for B in (motion.trajectory.B, B_FAST, B_MID):
        assert motion.energy(B) == pytest.approx(oracle.energy(B), rel=3e-4)


def test_lower_gains_track_worse_and_measure_more():
    """The choice of a = 80: a = 20 tracks the friction-dominated wrist poorly and the
    measured energy departs from the friction-aware model's by percents."""
    oracle = FrictionAwareEnergyCost.of_plant(ExecutedMotion(FRICTION).plant)
    B = seed_trajectory().B
    E = {a: ExecutedMotion(FRICTION, TrackingConfig(rate=a)).run(B) for a in (20.0, 80.0)}
    assert E[20.0].tracking_max_abs_error_rad > 10 * E[80.0].tracking_max_abs_error_rad
    assert abs(E[20.0].energy_J / oracle.energy(B) - 1) > 0.01
    assert abs(E[80.0].energy_J / oracle.energy(B) - 1) < 3e-4


def test_compiled_motion_matches_drake_multibody_plant():
    """0.5 s of the motion with friction, damping and a payload: the compiled loop
    (implicit Euler, 16 steps a period) against Drake's MultibodyPlant with
    JointFriction and Radau3 at 1e-6: the energy to 4e-4 (measured 1.9e-4: the O(h)
    lag of a motion cut short, which cancels over a whole one, see the slow test),
    the tracking errors to 1e-3 of each other."""
    cfg = PlantConfig(viscous=0.5, coulomb=0.3, payload_kg=1.0)
    motion = ExecutedMotion(cfg, TrackingConfig(substeps=16), duration=0.5)
    a, b = motion.run(motion.trajectory.B), run_drake_motion(motion, motion.trajectory.B)
    assert b.status == "ok"
    assert a.energy_J == pytest.approx(b.energy_J, rel=4e-4)
    np.testing.assert_allclose(a.per_joint_J, b.per_joint_J, rtol=1e-3, atol=1e-6)
    np.testing.assert_allclose(a.per_joint_max_error_rad, b.per_joint_max_error_rad,
                               rtol=1e-3, atol=1e-9)


@pytest.mark.slow
@pytest.mark.parametrize("cfg", [IDEAL, PlantConfig(viscous=0.5, coulomb=0.3, payload_kg=1.0)],
                         ids=["ideal", "friction-payload"])
def test_full_motion_matches_drake_at_one_step_a_period(cfg):
    """The default (one implicit step a period) over the whole 8 s motion: the h/2 lag
    of the sampled velocity cancels between start and end (power 0 at both): measured
    2e-7 (ideal) and 3e-6 (friction, payload) relative; Drake ~40 s, compiled ~30 ms."""
    motion = ExecutedMotion(cfg)
    a, b = motion.run(motion.trajectory.B), run_drake_motion(motion, motion.trajectory.B)
    assert a.energy_J == pytest.approx(b.energy_J, rel=1e-5)


def test_substeps_converge(model):
    Es = [ExecutedMotion(FRICTION, TrackingConfig(substeps=s)).energy(B_FAST) for s in (1, 4)]
    assert Es[0] == pytest.approx(Es[1], rel=1e-5)


def test_noise_is_seeded_per_motion_and_biases_the_meter():
    noisy = ExecutedMotion(PlantConfig(viscous=0.5, coulomb=0.3, noise=0.005, seed=3))
    B = seed_trajectory().B
    a, b = noisy.run(B), noisy.run(B)
    assert a.energy_J == b.energy_J  # the same B measures the same, in any process
    c = noisy.run(B, repeat=1)
    assert c.energy_J != a.energy_J
    other = ExecutedMotion(PlantConfig(viscous=0.5, coulomb=0.3, noise=0.005, seed=4)).run(B)
    assert other.energy_J != a.energy_J
    clean = ExecutedMotion(FRICTION).energy(B)
    assert a.energy_J > a.true_energy_J > clean  # |tau (v + n)| and the noisy torques


def test_a_diverging_loop_is_reported_not_flooded():
    """a T = 5: the sampled loop is unstable; the motion stops, status diverged."""
    r = ExecutedMotion(IDEAL, TrackingConfig(rate=5000.0)).run(seed_trajectory().B)
    assert r.status == "diverged" and r.energy_J == float("inf") and r.t_end_s < 8.0


def test_block_in_the_es_diagram_runs_one_motion_per_iteration(ideal):
    block = ExecutedEnergyBlock(ideal)
    lo, hi = normalize(B_MIN), normalize(B_MAX)
    design = es_design_for(normalize(seed_trajectory().B), lo, hi,
                           MapScales(np.ones(7), np.ones(7), 38.0, 0), max_iterations=6,
                           kappa=1e-3)
    built = make_es_diagram(design, ExecutedEnergyBlock(ideal))
    assert built["cost"].get_output_port(0).get_name() == "cost"
    r = run_es(design, block)
    assert r.iterations == 6 and block.evaluations == len(block.history) >= 6
    first = block.history[0]
    assert first["energy_J"] == pytest.approx(ideal.energy(first["B"]), rel=1e-12)
    assert r.history_E[0] == pytest.approx(first["energy_J"], rel=1e-12)


def test_ga_on_the_plant_is_deterministic_across_workers():
    motion = ExecutedMotion(FRICTION, duration=2.0)
    one = run_ga_core(motion, seed=1, population=6, generations=2, workers=1, tol_fun=0)
    two = run_ga_core(motion, seed=1, population=6, generations=2, workers=2, tol_fun=0)
    np.testing.assert_array_equal(one["B"], two["B"])
    assert one["energy_J"] == two["energy_J"]
    rows = np.array([B_MID, B_FAST])
    np.testing.assert_array_equal(energy_batch_parallel(motion, rows, 2),
                                  motion.energy_batch(rows))


@pytest.mark.parametrize("kw, named", [
    ({"viscous": -0.5}, "-0.5"), ({"coulomb": float("nan")}, "nan"),
    ({"viscous": float("inf")}, "inf"), ({"payload_kg": -1.0}, "-1.0"),
    ({"payload_kg": 50.0}, "50.0"), ({"noise": -0.1}, "-0.1"),
    ({"coulomb_velocity": 0.0}, "> 0"), ({"seed": -1}, "-1"),
])
def test_bad_plant_config_is_one_line(kw, named):
    with pytest.raises(ArmlabInputError) as err:
        PlantConfig(**kw)
    assert named in str(err.value) and "\n" not in str(err.value)


@pytest.mark.parametrize("kw, named", [({"rate": 0.0}, "0.0"), ({"period": -1e-3}, "-0.001"),
                                       ({"substeps": 0}, "0")])
def test_bad_tracking_config_is_one_line(kw, named):
    with pytest.raises(ArmlabInputError) as err:
        TrackingConfig(**kw)
    assert named in str(err.value)


@pytest.mark.slow
def test_es_under_velocity_noise_still_reaches_the_noise_free_optimum():
    """0.01 rad/s of velocity noise (the measured energy noisy to ~0.08 J): ES's gain,
    set from probes wide enough for the noise (NOISY_PROBE_AMPLITUDE), still takes it
    within 1 % of the optimum ES finds without noise, both measured noise-free. With
    probes at the dither amplitude it stalled 14.7 % above."""
    from armlab.experiments.energy_on_plant import OnPlantConfig, es_on_plant

    plant = dict(viscous=0.5, coulomb=0.3)
    clean = OnPlantConfig(plant=PlantConfig(**plant)).motion()
    noisy = OnPlantConfig(plant=PlantConfig(**plant, noise=0.01)).motion()
    B_clean, _, _ = es_on_plant(clean)
    B_noisy, rec, _ = es_on_plant(noisy)
    assert rec["cost_noise_sigma_J"] > 0.01 and rec["probe_amplitude"] > 0.05
    assert clean.energy(B_noisy) <= 1.01 * clean.energy(B_clean)
