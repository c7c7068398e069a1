"""ES on a noisy plant: the probe-width rule, the noise-free design left alone, and the
distribution of ES's gap over noise seeds."""

import math
from dataclasses import replace

import numpy as np
import pytest

from armlab.diagrams.executed_motion import STREAM_DESIGN, STREAM_RUN, ExecutedMotion
from armlab.errors import ArmlabInputError
from armlab.experiments.energy_on_plant import (
    CURVATURE_NOISE_FRACTION,
    design_scales,
    probe_width,
)
from armlab.experiments.energy_on_plant_compare import CompareConfig
from armlab.experiments.energy_on_plant_seeds import NoiseSeedsConfig, run_noise_seeds, summarize
from armlab.models.realistic_plant import PlantConfig
from armlab.optimization.extremum_seeking import estimate_map_scales
from armlab.optimization.nlp import solve_nlp
from armlab.optimization.plant_energy import FrictionAwareEnergyCost
from armlab.optimization.trajectory import B_MAX, B_MIN, denormalize, normalize, seed_trajectory

A_DITHER, A_MAX = 0.05, 0.8


@pytest.mark.parametrize("curvature", [0.5, 1.9, 10.0])
def test_probe_width_is_the_dither_amplitude_without_noise(curvature):
    assert probe_width(0.0, curvature, A_DITHER, A_MAX) == A_DITHER


@pytest.mark.parametrize("curvature", [1.0, 1.9])
def test_probe_width_grows_as_the_root_of_the_noise_until_the_box(curvature):
    """In between the clips a = (sqrt(6) sigma_E / (rho c))^(1/2): the curvature's noise
    sqrt(6) sigma_E / a^2 is then rho c exactly."""
    sigmas = np.array([1e-5, 1e-4, 1e-3, 4e-3])
    a = np.array([probe_width(s, curvature, A_DITHER, A_MAX) for s in sigmas])
    expected = np.sqrt(math.sqrt(6.0) * sigmas / (CURVATURE_NOISE_FRACTION * curvature))
    np.testing.assert_allclose(a, np.clip(expected, A_DITHER, A_MAX), rtol=1e-12)
    inside = (expected > A_DITHER) & (expected < A_MAX)
    assert inside.sum() >= 2
    np.testing.assert_allclose(math.sqrt(6.0) * sigmas[inside] / a[inside] ** 2,
                               CURVATURE_NOISE_FRACTION * curvature, rtol=1e-12)
    assert np.all(np.diff(a) >= 0)
    assert probe_width(1.0, curvature, A_DITHER, A_MAX) == A_MAX
    assert probe_width(1e-3, 0.0, A_DITHER, A_MAX) == A_MAX  # no curvature seen: widest


def test_noise_free_design_probes_at_the_dither_amplitude_as_before():
    """sigma_E = 0: no pilot, the 2n + 1 probes of estimate_map_scales at the dither
    amplitude, bit for bit (the noise-free ES design is unchanged)."""
    motion = ExecutedMotion(PlantConfig(viscous=0.5, coulomb=0.3), duration=2.0)
    B0, lo, hi = normalize(seed_trajectory().B), normalize(B_MIN), normalize(B_MAX)

    def fn(Bn):
        return motion.energy(denormalize(Bn), key=(STREAM_DESIGN, 0))

    scales, a, pilot = design_scales(fn, B0, lo, hi, A_DITHER, 0.0)
    plain = estimate_map_scales(lambda Bn: motion.energy(denormalize(Bn)), B0, lo, hi,
                                A_DITHER, "log")
    assert a == A_DITHER and pilot is None and scales.evaluations == 15
    np.testing.assert_array_equal(scales.curvature, plain.curvature)
    np.testing.assert_array_equal(scales.gradient, plain.gradient)


def test_noisy_design_widens_the_probes_by_the_rule():
    motion = ExecutedMotion(PlantConfig(viscous=0.5, coulomb=0.3, noise=0.01), duration=2.0)
    B0, lo, hi = normalize(seed_trajectory().B), normalize(B_MIN), normalize(B_MAX)
    probes = iter(range(100))

    def fn(Bn):
        return motion.energy(denormalize(Bn), key=(STREAM_DESIGN, next(probes)))

    sigma_E = 0.02
    scales, a, pilot = design_scales(fn, B0, lo, hi, A_DITHER, sigma_E)
    u0 = np.log(B0)
    a_max = float(np.min(np.minimum(u0 - np.log(lo), np.log(hi) - u0)))
    assert a == probe_width(sigma_E, pilot, A_DITHER, a_max) and A_DITHER < a <= a_max
    assert scales.evaluations == (15 if a == a_max else 30)


def test_summary_of_gaps():
    s = summarize([0.1, 0.2, 0.3, 0.4, 2.0], 1.5)
    assert s["median_gap_pct"] == 0.3 and s["max_gap_pct"] == 2.0 and s["min_gap_pct"] == 0.1
    assert s["p90_gap_pct"] == pytest.approx(0.4 + 0.6 * 1.6, rel=1e-12)
    assert s["fraction_below_model_optimum"] == 0.8 and s["seeds"] == 5


@pytest.mark.parametrize("kw, named", [({"seeds": 0}, "0"), ({"seeds": -2}, "-2"),
                                       ({"workers": 0}, "0")])
def test_bad_noise_seeds_config_is_one_line(kw, named):
    compare = CompareConfig(plant=PlantConfig(noise=0.01))
    with pytest.raises(ArmlabInputError) as err:
        NoiseSeedsConfig(compare, **{"seeds": 2, **kw})
    assert named in str(err.value) and "\n" not in str(err.value)


def test_noise_seeds_need_noise():
    with pytest.raises(ArmlabInputError, match="--noise"):
        NoiseSeedsConfig(CompareConfig(plant=PlantConfig(viscous=0.5, coulomb=0.3)), 3)


#: targets at 0.01 rad/s of velocity noise over 20 noise seeds: ES's gap to the
#: noise-free plant optimum (median, 90th percentile, %) and the share of seeds below
#: the model's optimum executed
TARGET_MEDIAN_PCT, TARGET_P90_PCT, TARGET_BELOW_MODEL = 0.5, 1.0, 0.9
SEEDS = 20
MISSED = ("missed as measured: at 0.01 rad/s the noisy plant's own optimum has joint 0 "
          "inside its range, ~2 % above the noise-free optimum "
          "(test_noisy_plant_optimum_along_joint_0; docs/energy_on_plant.md)")


@pytest.fixture(scope="module")
def distribution():
    """ES over noise seeds 0..19 at 0.01 rad/s, one worker (~6-13 min)."""
    plant = PlantConfig(viscous=0.5, coulomb=0.3, noise=0.01)
    return run_noise_seeds(NoiseSeedsConfig(CompareConfig(plant=plant), SEEDS, 1)).to_json()


@pytest.mark.slow
def test_es_under_velocity_noise_optimizes_the_plant_it_runs_on(distribution):
    """Every seed measures its noise, settles before it stops, and ends within 1 % of
    the plant optimum's energy on the noisy plant it ran on (the target's 1 % on the
    map ES sees: mean of 8 paired repeats; B* is not that plant's optimum, so ES may
    end below it)."""
    es = distribution["es"]
    assert [x["seed"] for x in es["runs"]] == list(range(SEEDS))
    for x in es["runs"]:
        assert x["cost_noise_sigma_J"] > 0.02 and x["settling"]["settling_started"], x["seed"]
        ref = x["noisy_plant_energy_J"]["plant_optimum"]
        assert x["es_minus_plant_optimum_on_noisy_plant_J"] <= 0.01 * ref, x["seed"]


def _gaps(distribution):
    return [round(x["gap_to_plant_optimum_pct"], 3) for x in distribution["es"]["runs"]]


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason=MISSED)
def test_es_under_velocity_noise_median_gap(distribution):
    assert distribution["es"]["median_gap_pct"] <= TARGET_MEDIAN_PCT, _gaps(distribution)


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason=MISSED)
def test_es_under_velocity_noise_p90_gap(distribution):
    assert distribution["es"]["p90_gap_pct"] <= TARGET_P90_PCT, _gaps(distribution)


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason=MISSED)
def test_es_under_velocity_noise_beats_the_model_optimum(distribution):
    es = distribution["es"]
    assert es["fraction_below_model_optimum"] >= TARGET_BELOW_MODEL, _gaps(distribution)


@pytest.mark.slow
@pytest.mark.parametrize("noise", [0.005, 0.01, 0.02])
def test_noisy_plant_optimum_along_joint_0(noise):
    """Why the noise-free optimum is out of reach of any optimizer of the measured
    energy above ~0.01 rad/s: from B* (joint 0 on its lower bound), ln B_0 swept over
    its range, the noisy plant's energy (mean of 12 paired repeats). The derivative
    action turns velocity noise into torque chatter, largest on the heavy joint 0, and
    |tau v| rectifies it, the less the larger the motion's own torque: faster joint-0
    motions cost less chatter. At 0.005 rad/s the bound stays the noisy plant's
    optimum along joint 0; at 0.01 and 0.02 rad/s that optimum is a point where the
    noise-free energy is more than 1 % above E(B*), lower than B* by more than two
    standard errors of the paired difference."""
    plant = PlantConfig(viscous=0.5, coulomb=0.3)
    clean, noisy = ExecutedMotion(plant), ExecutedMotion(replace(plant, noise=noise, seed=77))
    oracle = FrictionAwareEnergyCost.of_plant(clean.plant)
    B_star = solve_nlp(oracle, seed=0, starts=8)["B"]
    u = np.linspace(math.log(B_MIN[0]), math.log(B_MAX[0]), 11)
    E = np.empty((u.size, 12))
    E_clean = np.empty(u.size)
    for i, ui in enumerate(u):
        B = np.array(B_star, float)
        B[0] = math.exp(ui)
        E[i] = [noisy.energy(B, bounded=False, key=(STREAM_RUN, r)) for r in range(12)]
        E_clean[i] = clean.energy(B, bounded=False)
    assert int(np.argmin(E_clean)) == 0  # noise-free: joint 0 on its lower bound
    k = int(np.argmin(E.mean(axis=1)))
    d = E[k] - E[0]
    if noise <= 0.005:
        assert k == 0, E.mean(axis=1)
    else:
        assert E_clean[k] > 1.01 * E_clean[0], (k, E_clean)
        assert d.mean() < -2.0 * d.std(ddof=1) / math.sqrt(d.size), d
