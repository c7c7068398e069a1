"""The on-plant table: five B's, each executed on the same plant.

Rows (``name``):

* ``nominal``: Table 2.6's B;
* ``model-optimum``: SNOPT on the seed's model (2.24), B*_model, then executed;
* ``es-on-plant``: ES on the executed motion, B*_ES (:func:`es_on_plant`);
* ``plant-optimum``: the oracle, SNOPT on the friction-aware model of this very plant
  (its damping, friction and payload, which only the simulation knows:
  :meth:`FrictionAwareEnergyCost.of_plant`); its ``oracle_energy_J`` (model) is
  checked against its ``plant_energy_J`` (executed) in ``oracle_check``;
* ``fitted-model-optimum``: SNOPT on the model whose friction (and payload) were
  fitted from executed motions (:func:`armlab.optimization.friction_fit.fit_friction`:
  the nominal motion, B*_model's and :data:`FIT_RANDOM_MOTIONS` seeded log-uniform
  B's in the box; their motions count as the row's evaluations).

Every row: ``B``, ``plant_energy_J`` (measured on the plant, noisy if the plant is),
``plant_true_energy_J`` (the same sum with the true velocity), ``model_energy_J`` (the
seed's model at B), ``oracle_energy_J``, ``tracking_max_abs_error_rad``,
``saturated``, ``evaluations`` (``plant_evaluations`` executed motions,
``model_evaluations`` model evaluations), ``wall_s`` and ``gap_to_plant_optimum_pct``:
100 (E(B) - E(B_oracle)) / E(B_oracle), both executed on the noise-free plant (the
quality of B itself, whatever noise the search had to cope with). On a noisy plant
one ES run is one draw: :mod:`armlab.experiments.energy_on_plant_seeds` runs its row
over noise seeds (``--noise-seeds N``).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from armlab.diagrams.executed_motion import ExecutedMotion, TrackingConfig
from armlab.experiments.energy_on_plant import (
    es_on_plant,
    executed_record,
    finite_or_none,
    nlp_on_model,
)
from armlab.experiments.energy_optimize import ESSettings
from armlab.experiments.energy_setup import EnergySetup
from armlab.io import write_result_json
from armlab.models.realistic_plant import PlantConfig
from armlab.optimization.friction_fit import fit_friction
from armlab.optimization.nlp import solve_nlp
from armlab.optimization.plant_energy import FrictionAwareEnergyCost
from armlab.optimization.trajectory import B_MAX, B_MIN

ROWS = ("nominal", "model-optimum", "es-on-plant", "plant-optimum", "fitted-model-optimum")
FIT_RANDOM_MOTIONS = 2


@dataclass(frozen=True)
class CompareConfig:
    """Five B's of (2.9), each executed on the same plant (module docstring).

    Attributes:
        setup: the arm and the seed's model, as in
            :class:`~armlab.experiments.energy_on_plant.OnPlantConfig`.
        plant: the realistic plant.
        tracking: the tracking loop.
        seed: seed of the NLP starts and of the fit's random motions.
        starts: NLP starts of each solve.
        es: the ES design of the ``es-on-plant`` row.
    """

    setup: EnergySetup = field(default_factory=EnergySetup)
    plant: PlantConfig = field(default_factory=PlantConfig)
    tracking: TrackingConfig = field(default_factory=TrackingConfig)
    seed: int = 0
    starts: int = 8
    es: ESSettings = field(default_factory=ESSettings)

    def __post_init__(self):
        self.es.check()


@dataclass
class CompareResult:
    """The table: one dict per row (energies in J, B in 1/s^C_i, gaps in %), and the
    record (the plant, the oracle check)."""

    rows: list
    record: dict

    def to_json(self) -> dict:
        """The record with the rows (what ``armlab energy compare-on-plant --json``
        prints)."""
        return {**self.record, "rows": list(self.rows)}

    def row(self, name: str) -> dict:
        """The row named ``name`` (one of :data:`ROWS`)."""
        return next(r for r in self.rows if r["name"] == name)

    def write(self, out) -> dict:
        """``compare_on_plant.json`` into folder ``out``."""
        path = Path(out) / "compare_on_plant.json"
        write_result_json(path, self.to_json())
        return {"json": path.name}


def _fit_B(seed: int, count: int) -> list:
    rng = np.random.default_rng([seed, 13])
    return [np.exp(rng.uniform(np.log(B_MIN), np.log(B_MAX))) for _ in range(count)]


def run_compare_on_plant(config: CompareConfig = CompareConfig(), progress=None) -> CompareResult:
    """The five rows (module docstring) on the plant of ``config``."""
    s = config.setup
    model_cost = s.cost()
    motion = ExecutedMotion(config.plant, config.tracking, s.arm, s.options,
                            duration=s.N * s.dt)
    clean = motion if config.plant.noise == 0 else ExecutedMotion(
        replace(config.plant, noise=0.0), config.tracking, s.arm, s.options,
        duration=s.N * s.dt)
    oracle = FrictionAwareEnergyCost.of_plant(motion.plant, model_cost.trajectory, s.N, s.dt)
    motion.energy(motion.trajectory.B)  # compiled kernels loaded before any clock
    model_cost.energy(model_cost.trajectory.B)
    oracle.energy(model_cost.trajectory.B)
    rows = []

    def add(name, B, plant_evals, model_evals, wall, **extra):
        rec = executed_record(motion, B, model_cost, oracle)
        rec.update(name=name, B=np.asarray(B, float).tolist(),
                   evaluations=int(plant_evals + model_evals),
                   plant_evaluations=int(plant_evals), model_evaluations=int(model_evals),
                   wall_s=float(wall), **extra)
        if clean is not motion:
            rec["plant_noise_free_energy_J"] = finite_or_none(clean.energy(B, bounded=False))
        rows.append(rec)
        if progress is not None:
            progress(name)
        return rec

    t = time.perf_counter()
    motion.energy(motion.trajectory.B)
    add("nominal", motion.trajectory.B, 1, 0, time.perf_counter() - t)

    B_model, rec, _ = nlp_on_model(model_cost, config.seed, config.starts)
    add("model-optimum", B_model, 0, rec["evaluations"], rec["wall_s"])

    B_es, rec, _ = es_on_plant(motion, config.es)
    add("es-on-plant", B_es, rec["evaluations"], 0, rec["wall_s"], iterations=rec["iterations"],
        stopped_by=rec["stopped_by"], tol_E=rec["tol_E"],
        cost_noise_sigma_J=rec["cost_noise_sigma_J"])

    r = solve_nlp(oracle, seed=config.seed, starts=config.starts)
    add("plant-optimum", r["B"], 0, r["evaluations"], r["wall_s"],
        note="oracle: SNOPT on the friction-aware model of this plant")

    start = time.perf_counter()
    fit_Bs = [motion.trajectory.B, B_model] + _fit_B(config.seed, FIT_RANDOM_MOTIONS)
    logs = [motion.run(B, record=True, bounded=False).logs for B in fit_Bs]
    fit = fit_friction(motion.model, logs, motion.tracking.period,
                       config.plant.coulomb_velocity, smooth=config.plant.noise > 0)
    fitted = FrictionAwareEnergyCost(fit.fitted_dynamics(motion.model), fit.viscous,
                                     fit.coulomb, config.plant.coulomb_velocity,
                                     model_cost.trajectory, s.N, s.dt)
    fit_wall = time.perf_counter() - start
    r = solve_nlp(fitted, seed=config.seed, starts=config.starts)
    add("fitted-model-optimum", r["B"], len(fit_Bs), r["evaluations"], fit_wall + r["wall_s"],
        fitted_model_energy_J=fitted.energy(r["B"], bounded=False), fit=fit.as_dict())

    key = "plant_energy_J" if clean is motion else "plant_noise_free_energy_J"
    return CompareResult(rows, _compare_record(rows, key, motion, model_cost, s))


def _compare_record(rows, key: str, motion, model_cost, s) -> dict:
    """The quality of each B on the noise-free plant, against the oracle's (the gap and
    saving keys of every row), and the record."""
    E_star = next(x for x in rows if x["name"] == "plant-optimum")[key]
    E_nom = rows[0][key]
    for x in rows:
        E = x[key]
        x["gap_to_plant_optimum_pct"] = None if E is None else 100.0 * (E - E_star) / E_star
        x["saving_on_plant_pct"] = None if E is None else 100.0 * (E_nom - E) / E_nom
    po = next(x for x in rows if x["name"] == "plant-optimum")
    es = next(x for x in rows if x["name"] == "es-on-plant")
    return {
        "plant": motion.describe(), "model_options": model_cost.options.describe(),
        "arm": motion.arm, "N": s.N, "dt_s": s.dt,
        "oracle_check": {"B": po["B"], "model_energy_J": po["oracle_energy_J"],
                         "executed_energy_J": po[key],
                         "relative_difference": (po[key] - po["oracle_energy_J"])
                         / po["oracle_energy_J"]},
        "es_within_1pct_of_plant_optimum": bool(es["gap_to_plant_optimum_pct"] is not None
                                                and es["gap_to_plant_optimum_pct"] <= 1.0),
        "model_optimum_gap_pct": rows[1]["gap_to_plant_optimum_pct"],
        "fitted_model_optimum_gap_pct": rows[4]["gap_to_plant_optimum_pct"],
        "gap_energy_key": key,
    }
