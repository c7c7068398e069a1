"""The executed-motion energy: against the model, against friction, against Drake's
MultibodyPlant, inside the ES diagram and the GA, with noise and when it diverges."""

from dataclasses import replace

import numpy as np
import pytest

from armlab.diagrams.executed_cost import ExecutedEnergyBlock, energy_batch_parallel
from armlab.diagrams.executed_motion import (
    STREAM_BATCH,
    STREAM_ES,
    STREAM_REPEAT,
    STREAM_RUN,
    ExecutedMotion,
    TrackingConfig,
    noise_key,
    offline_velocity,
)
from armlab.simulation.executed_motion import run_drake_motion
from armlab.diagrams.extremum_seeking import make_es_diagram
from armlab.simulation.extremum_seeking import run_es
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


def test_noisy_compiled_motion_matches_drake_with_the_velocity_filter():
    """0.5 s under 0.01 rad/s of velocity noise: the compiled loop (its law reading the
    drive's filter) against the Drake diagram with VelocityFilterSystem between the
    sensor and the law: the delivered energy (true velocity) to 2e-3 and the tracking
    errors to 5e-3 of each other (measured 8.8e-4 and 2.2e-3: the implicit Euler step's
    O(h) error grows with a torque that jumps every period, and the noise-driven errors
    are ~1e-4 rad; noise-free the same pair agrees to 1.8e-4 and 1.2e-4). Without the
    filter in the compiled loop they differ by 14 % and 7 %."""
    cfg = PlantConfig(viscous=0.5, coulomb=0.3, noise=0.01)
    motion = ExecutedMotion(cfg, TrackingConfig(substeps=16), duration=0.5)
    B = motion.trajectory.B
    a, b = motion.run(B), run_drake_motion(motion, B)
    assert b.status == "ok" and motion.velocity_filter is not None
    np.testing.assert_allclose(a.per_joint_max_error_rad, b.per_joint_max_error_rad,
                               rtol=5e-3, atol=1e-9)
    assert a.true_energy_J == pytest.approx(b.true_energy_J, rel=2e-3)
    raw = ExecutedMotion(cfg, TrackingConfig(substeps=16, filter_order=0), duration=0.5).run(B)
    assert abs(raw.true_energy_J / b.true_energy_J - 1) > 5e-2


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


NOISY = PlantConfig(viscous=0.5, coulomb=0.3, noise=0.005, seed=3)


def test_noise_is_seeded_per_evaluation_and_biases_the_meter():
    noisy = ExecutedMotion(NOISY)
    B = seed_trajectory().B
    a, b = noisy.run(B), noisy.run(B, key=(STREAM_RUN, 0))
    assert a.energy_J == b.energy_J  # the default key is run 0
    for key in [(STREAM_RUN, 1), (STREAM_REPEAT, 0), (STREAM_ES, 0)]:
        assert noisy.run(B, key=key).energy_J != a.energy_J
    other = ExecutedMotion(replace(NOISY, seed=4)).run(B)
    assert other.energy_J != a.energy_J
    clean = ExecutedMotion(FRICTION).energy(B)
    assert a.true_energy_J > clean  # the derivative action on noise: real torque chatter


@pytest.mark.parametrize("noise", [0.005, 0.01, 0.02])
def test_offline_meter_removes_most_of_the_rectification_bias(noise):
    """The raw servo-rate sum |tau (v + n)| T_c reads above the energy the actuators
    delivered (|tau v| T_c, true v) by the rectified noise; the meter's zero-phase
    filtered velocity leaves at most a fifth of that bias."""
    noisy = ExecutedMotion(replace(NOISY, noise=noise))
    r = noisy.run(seed_trajectory().B, record=True)
    raw = float(np.sum(np.abs(r.logs["tau"] * r.logs["qd_measured"]))) * noisy.tracking.period
    assert raw - r.true_energy_J > 0.05 * noise / 0.005
    assert abs(r.energy_J - r.true_energy_J) < 0.2 * (raw - r.true_energy_J)


@pytest.mark.parametrize("half", [1, 6, 20])
def test_offline_velocity_is_zero_phase_and_averages_the_noise(half):
    K = 4000
    t = np.arange(K)[:, None] * 1e-3
    ramp = np.hstack([2.0 * t - 1.0, np.full_like(t, 0.3)])
    f = offline_velocity(ramp, half)
    # a centred mean leaves a line unchanged (no delay) wherever the window is whole
    np.testing.assert_allclose(f[half:K - half], ramp[half:K - half], rtol=0, atol=1e-12)
    np.testing.assert_allclose(f[:, 1], 0.3, rtol=0, atol=1e-12)
    n = np.random.default_rng(7).standard_normal((40000, 2))
    var = offline_velocity(n, half)[half:-half].var(axis=0)
    np.testing.assert_allclose(var, 1.0 / (2 * half + 1), rtol=0.15)


@pytest.mark.parametrize("key", [(STREAM_ES, 0), (STREAM_ES, 117), (STREAM_BATCH, 5)])
def test_noise_of_an_evaluation_does_not_depend_on_the_last_bits_of_B(key):
    """B one ulp apart (what BLAS or SIMD leave between machines): the same noise, so
    the measurements differ by the motion's own O(ulp) change, not by a fresh draw
    (sigma_E ~ 0.05 J at 0.005 rad/s)."""
    noisy = ExecutedMotion(NOISY)
    B = seed_trajectory().B
    B_ulp = np.nextafter(B, np.inf)
    assert not np.array_equal(B, B_ulp)
    np.testing.assert_array_equal(noisy.velocity_noise(key), noisy.velocity_noise(key))
    a, b = noisy.run(B, key=key), noisy.run(B_ulp, key=key)
    assert b.energy_J == pytest.approx(a.energy_J, rel=1e-9, abs=0)
    fresh = noisy.run(B_ulp, key=(key[0], key[1] + 1))
    assert abs(fresh.energy_J - a.energy_J) > 1e-4


@pytest.mark.parametrize("key", [(0, -1), (0, 1.0), (True, 2), (-1,)])
def test_bad_noise_key_is_one_line(key):
    with pytest.raises(ArmlabInputError) as err:
        noise_key(*key)
    assert "\n" not in str(err.value)


@pytest.mark.parametrize("key", [None, (STREAM_ES, 3), (STREAM_BATCH, 9)])
def test_noise_free_motion_ignores_the_key(key):
    """Noise off: no draw at all, the key cannot change a bit of the result."""
    motion = ExecutedMotion(FRICTION, duration=1.0)
    assert motion.velocity_noise(key).shape == (0, 7)
    assert motion.run(B_FAST, key=key).energy_J == motion.run(B_FAST).energy_J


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


@pytest.mark.parametrize("cfg", [FRICTION, replace(NOISY, noise=0.01)], ids=["clean", "noisy"])
def test_ga_on_the_plant_is_deterministic_across_workers(cfg):
    """With noise, each individual's noise is keyed by the GA's evaluation count, not by
    the worker that runs it."""
    motion = ExecutedMotion(cfg, duration=2.0)
    one = run_ga_core(motion, seed=1, population=6, generations=2, workers=1, tol_fun=0)
    two = run_ga_core(motion, seed=1, population=6, generations=2, workers=2, tol_fun=0)
    np.testing.assert_array_equal(one["B"], two["B"])
    assert one["energy_J"] == two["energy_J"]
    rows = np.array([B_MID, B_FAST, B_MID])
    for first in (None, 4):
        np.testing.assert_array_equal(energy_batch_parallel(motion, rows, 2, first),
                                      motion.energy_batch(rows, first=first))
    if cfg.noise:  # row i is evaluation first + i
        assert motion.energy_batch(rows, first=4)[2] == motion.energy(B_MID,
                                                                      key=(STREAM_BATCH, 6))


def test_block_keys_the_noise_of_each_iteration_on_the_seekers_l():
    motion = ExecutedMotion(NOISY, duration=1.0)
    block = ExecutedEnergyBlock(motion)
    design = es_design_for(normalize(seed_trajectory().B), normalize(B_MIN), normalize(B_MAX),
                           MapScales(np.ones(7), np.ones(7), 38.0, 0), max_iterations=5,
                           kappa=1e-3)
    r = run_es(design, block)
    assert block.evaluations == len(block.history) == r.iterations == 5
    for l, h in enumerate(block.history):
        assert h["energy_J"] == motion.energy(h["B"], key=(STREAM_ES, l))
        assert r.history_E[l] == h["energy_J"]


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
                                       ({"substeps": 0}, "0"), ({"filter_order": 3}, "3")])
def test_bad_tracking_config_is_one_line(kw, named):
    with pytest.raises(ArmlabInputError) as err:
        TrackingConfig(**kw)
    assert named in str(err.value)
