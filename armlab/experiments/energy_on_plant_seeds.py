"""ES on a noisy plant as a distribution over noise seeds (``compare-on-plant --noise-seeds``).

One ES run under velocity noise is one draw: its B depends on the noise it met. The
distribution runs the ``es-on-plant`` row of
:mod:`armlab.experiments.energy_on_plant_compare` for the plant's noise seeds
0..N-1 (the noise of each evaluation keyed by (seed, stream, index) alone,
:mod:`armlab.diagrams.executed_motion`, so every seed gives the same B on every
machine) and the deterministic rows once, noise-free: the model's optimum (SNOPT on
the seed's model, executed) and the plant's optimum (the oracle, SNOPT on the
friction-aware model of this plant, executed). Each B is judged executed on the
noise-free plant: gap % = 100 (E(B) - E(B_oracle)) / E(B_oracle).

Reported: median and 90th percentile of ES's gap (linear interpolation between order
statistics, :func:`numpy.quantile`), min, max, the fraction of seeds whose gap is
below the model optimum's, and every seed's gap, B and run record.

The noise-free plant is not the plant ES ran on: velocity noise enters the torques
(the derivative gain acts on the measured velocity) and the meter rectifies it
(E|tau (v + n)| >= |tau v|), and both depend on B, so the noisy plant's optimum is
not the noise-free one. Each seed therefore also judges ES's B, the oracle's and
the model's on the noisy plant itself: the mean measured energy of
:data:`~armlab.experiments.energy_on_plant.NOISE_REPEATS` runs ``(STREAM_RUN, 1..R)``,
the same noise for the three B's (a paired comparison; none of these runs is one of
ES's evaluations), and how often ES's B measures less than the oracle's.
"""

from __future__ import annotations

import multiprocessing as mp
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from armlab.diagrams.executed_motion import STREAM_RUN, ExecutedMotion
from armlab.errors import ArmlabInputError
from armlab.experiments.energy_on_plant import NOISE_REPEATS, es_on_plant, nlp_on_model
from armlab.experiments.energy_on_plant_compare import CompareConfig
from armlab.experiments.result import Result
from armlab.optimization.nlp import solve_nlp
from armlab.optimization.plant_energy import FrictionAwareEnergyCost
from armlab.validation import positive_int

#: the quantile of the gap reported beside the median
QUANTILE = 0.9


@dataclass(frozen=True)
class NoiseSeedsConfig:
    """ES's gap over noise seeds 0..seeds-1 on the plant of ``compare``.

    Attributes:
        compare: the plant (velocity noise > 0), tracking, model, NLP seed and starts,
            ES design (:class:`~armlab.experiments.energy_on_plant_compare.CompareConfig`;
            its plant's own noise seed is replaced by each of 0..seeds-1).
        seeds: how many noise seeds.
        workers: processes running the seeds (the result does not depend on it).
    """

    compare: CompareConfig
    seeds: int
    workers: int = 1

    def __post_init__(self):
        positive_int("noise seeds", self.seeds)
        positive_int("workers", self.workers)
        if self.compare.plant.noise <= 0.0:
            raise ArmlabInputError("--noise-seeds needs velocity noise: --noise SIGMA > 0, got "
                                   f"{self.compare.plant.noise!r}")


def _motion(config: CompareConfig, plant) -> ExecutedMotion:
    s = config.setup
    return ExecutedMotion(plant, config.tracking, s.arm, s.options, duration=s.N * s.dt)


_JOB = None  # (config, clean motion, E of the oracle's B, the oracle's B, the model's B)


def noisy_energy(motion: ExecutedMotion, B, repeats: int = NOISE_REPEATS) -> float:
    """Mean measured energy of B over runs ``(STREAM_RUN, 1..repeats)``, J."""
    return float(np.mean([motion.energy(B, bounded=False, key=(STREAM_RUN, 1 + r))
                          for r in range(repeats)]))


def _es_seed(seed: int) -> dict:
    config, clean, E_star, B_star, B_model = _JOB
    motion = _motion(config, replace(config.plant, seed=seed))
    B, rec, _ = es_on_plant(motion, config.es)
    E = clean.energy(B, bounded=False)
    noisy = {name: noisy_energy(motion, b) for name, b in
             (("es", B), ("plant_optimum", B_star), ("model_optimum", B_model))}
    return {"seed": seed, "gap_to_plant_optimum_pct": 100.0 * (E - E_star) / E_star,
            "noisy_plant_energy_J": noisy,
            "es_minus_plant_optimum_on_noisy_plant_J": noisy["es"] - noisy["plant_optimum"],
            "plant_noise_free_energy_J": E, "B": np.asarray(B, float).tolist(),
            "iterations": rec["iterations"], "evaluations": rec["evaluations"],
            "stopped_by": rec["stopped_by"], "settling": rec["settling"],
            "cost_noise_sigma_J": rec["cost_noise_sigma_J"],
            "probe_amplitude": rec["probe_amplitude"], "tol_E": rec["tol_E"],
            "wall_s": rec["wall_s"]}


def summarize(gaps, model_gap: float) -> dict:
    """Median, :data:`QUANTILE` quantile, min, max of the gaps (%), and the fraction
    of them below ``model_gap``."""
    g = np.asarray(gaps, dtype=float)
    return {"median_gap_pct": float(np.median(g)),
            "p90_gap_pct": float(np.quantile(g, QUANTILE)),
            "min_gap_pct": float(g.min()), "max_gap_pct": float(g.max()),
            "fraction_below_model_optimum": float(np.mean(g < model_gap)),
            "seeds": int(g.size)}


def _on_noisy_plant(runs) -> dict:
    d = np.array([r["es_minus_plant_optimum_on_noisy_plant_J"] for r in runs])
    return {"median_es_minus_plant_optimum_on_noisy_plant_J": float(np.median(d)),
            "fraction_below_plant_optimum_on_noisy_plant": float(np.mean(d < 0.0))}


@dataclass
class NoiseSeedsResult(Result):
    """The distribution's record (:meth:`to_json`)."""

    record: dict

    def write(self, out) -> dict:
        """``compare_on_plant_noise_seeds.json`` into folder ``out``."""
        return {"json": self.write_json(Path(out) / "compare_on_plant_noise_seeds.json").name}


def run_noise_seeds(config: NoiseSeedsConfig, progress=None) -> NoiseSeedsResult:
    """ES over noise seeds 0..N-1 against the noise-free deterministic rows (module
    docstring)."""
    global _JOB
    c = config.compare
    s = c.setup
    model_cost = s.cost()
    clean = _motion(c, replace(c.plant, noise=0.0))
    oracle = FrictionAwareEnergyCost.of_plant(clean.plant, model_cost.trajectory, s.N, s.dt)
    B_model, _, _ = nlp_on_model(model_cost, c.seed, c.starts)
    B_star = solve_nlp(oracle, seed=c.seed, starts=c.starts)["B"]
    E_star = clean.energy(B_star, bounded=False)
    E_model = clean.energy(B_model, bounded=False)
    model_gap = 100.0 * (E_model - E_star) / E_star
    _JOB = (c, clean, E_star, B_star, B_model)
    seeds = list(range(config.seeds))
    if config.workers > 1 and len(seeds) > 1:
        with mp.get_context("fork").Pool(min(config.workers, len(seeds))) as pool:
            runs = pool.map(_es_seed, seeds, chunksize=1)
    else:
        runs = []
        for k in seeds:
            runs.append(_es_seed(k))
            if progress is not None:
                progress(k + 1)
    record = {"plant": clean.describe(), "velocity_noise_rad_s": c.plant.noise,
              "arm": clean.arm, "noise_seeds": seeds,
              "plant_optimum": {"B": np.asarray(B_star, float).tolist(), "energy_J": E_star},
              "model_optimum": {"B": np.asarray(B_model, float).tolist(), "energy_J": E_model,
                                "gap_to_plant_optimum_pct": model_gap},
              "es": {**summarize([r["gap_to_plant_optimum_pct"] for r in runs], model_gap),
                     **_on_noisy_plant(runs), "runs": runs},
              "gap": "100 (E(B) - E(B_oracle)) / E(B_oracle), both executed noise-free"}
    return NoiseSeedsResult(record)
