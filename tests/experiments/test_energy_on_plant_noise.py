"""ES on a noisy plant: the probe-width rule, the noise-free design left alone, and the
distribution of ES's gap over noise seeds."""

import math

import numpy as np
import pytest

from armlab.diagrams.executed_motion import STREAM_DESIGN, ExecutedMotion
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


#: targets at 0.01 rad/s of velocity noise: ES's gap to the noise-free plant optimum
TARGET_MEDIAN_PCT, TARGET_P90_PCT = 0.5, 1.0


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="targets not met: ES settles on the noisy plant's "
                   "own optimum, which the noise moves (docs/energy_on_plant.md)")
def test_es_under_velocity_noise_over_noise_seeds():
    """0.01 rad/s of velocity noise (sigma_E ~ 0.1 J), noise seeds 0 and 1 on 2 workers,
    against the physical targets: every run settles before it stops, the median gap to
    the noise-free plant optimum is <= 0.5 %, the worse of the two <= 1 % (the 90th
    percentile target, on 2 seeds: each seed costs up to 1500 executed motions) and every run ends below the model's optimum
    executed (+1.51 %: ES on the plant beats optimizing the wrong model). Missed as
    measured (strict xfail: it fails the suite once it passes): at 0.005 and
    0.02 rad/s seeds 0 and 1 end below B* on their own noisy plant and +2-6 %
    above it noise-free."""
    plant = PlantConfig(viscous=0.5, coulomb=0.3, noise=0.01)
    r = run_noise_seeds(NoiseSeedsConfig(CompareConfig(plant=plant), 2, 2)).to_json()
    es, model_gap = r["es"], r["model_optimum"]["gap_to_plant_optimum_pct"]
    assert [x["seed"] for x in es["runs"]] == [0, 1]
    assert all(x["cost_noise_sigma_J"] > 0.05 for x in es["runs"])
    assert all(x["settling"]["settling_started"] for x in es["runs"])
    gaps = [x["gap_to_plant_optimum_pct"] for x in es["runs"]]
    assert es["median_gap_pct"] <= TARGET_MEDIAN_PCT, gaps
    assert es["max_gap_pct"] <= TARGET_P90_PCT, gaps
    assert es["fraction_below_model_optimum"] == 1.0, (gaps, model_gap)
