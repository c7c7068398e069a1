"""Energy on the robot: optimize the energy the plant measures, not the model's.

Methods on the executed motion (:class:`armlab.diagrams.executed_motion.ExecutedMotion`,
the realistic plant of :class:`armlab.models.realistic_plant.PlantConfig`):

* ``es``: extremum seeking (2.26)-(2.30) with the executed-motion block in place of
  the StaticMap, one executed motion per iteration; the design's scales are measured
  on the plant (2n + 1 motions at B0). With velocity noise the stopping rule's
  tolerance is the noise's: R = :data:`NOISE_REPEATS` repeats of the nominal motion
  measure the cost's noise sigma_E, and the window means must agree to
  2 sigma_E sqrt(2 / P) (two standard deviations of a difference of two P-means);
  a tighter test could only stop by chance; and the probes that measure the
  curvature behind the gain are widened until the curvature's noise is a quarter of
  its signal (:func:`probe_width`); a first pass of that test only starts the
  settling phase (iterate averaging until the average is pinned to half a dither
  amplitude, :mod:`armlab.optimization.extremum_seeking`), whose average is the
  estimate returned. Every motion's noise is keyed by its place in
  the search (:mod:`armlab.diagrams.executed_motion`), never by B;
* ``ga``: the genetic algorithm of :mod:`armlab.optimization.ga` on the executed
  energy (population and generations default smaller than the seed's: each
  evaluation is a motion);
* ``nlp``: the model-based way: SNOPT on the seed's model (2.24), the optimum then
  executed on the plant (B*_model).

:func:`run_compare_on_plant` is the table of part 2 and 3 (module
:mod:`armlab.experiments.energy_on_plant_compare`).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from typing import Callable

import numpy as np

from armlab.diagrams.executed_cost import ExecutedEnergyBlock
from armlab.diagrams.executed_motion import (
    STREAM_DESIGN,
    STREAM_REPEAT,
    ExecutedMotion,
    TrackingConfig,
)
from armlab.simulation.extremum_seeking import run_es
from armlab.errors import ArmlabInputError
from armlab.experiments.energy_optimize import ESSettings
from armlab.experiments.energy_setup import EnergySetup
from armlab.experiments.result import Result
from armlab.io import finite_or_none
from armlab.models.realistic_plant import PlantConfig
from armlab.optimization import figures as figs
from armlab.optimization import ga
from armlab.optimization.es_design import DEFAULT_AMPLITUDE, DEFAULT_TOL_E, GAIN_MARGIN
from armlab.optimization.extremum_seeking import es_design_for, estimate_map_scales
from armlab.optimization.nlp import solve_nlp
from armlab.optimization.results import optimizer_result
from armlab.optimization.trajectory import B_MAX, B_MIN, denormalize, normalize

METHODS = ("es", "ga", "nlp")
#: Repeats of the nominal motion that measure the cost's noise (noisy plants only).
NOISE_REPEATS = 8
#: The curvature noise the design probes may leave, as a fraction rho of the
#: curvature: (1 - 1/GAIN_MARGIN) / 2 = 1/4, so that two standard deviations of the
#: noise stay inside the gain margin (a curvature estimate above half the true one
#: keeps kappa lambda < mu_max; :func:`probe_width`).
CURVATURE_NOISE_FRACTION = (1.0 - 1.0 / GAIN_MARGIN) / 2.0
#: GA defaults on the plant (each evaluation is an 8 s motion, ~30 ms).
GA_POPULATION = 40
GA_GENERATIONS = 50


@dataclass(frozen=True)
class OnPlantConfig:
    """Minimize the energy (2.13) the plant measures over the S-curve rates B of (2.9).

    Attributes:
        method: ``"es"``, ``"ga"`` or ``"nlp"`` (module docstring).
        setup: the arm and the seed's model (the controller's and the optimizers');
            N dt sets the motion's duration, s.
        plant: the realistic plant (friction, damping, saturation, payload, noise;
            :class:`armlab.models.realistic_plant.PlantConfig`).
        tracking: the tracking loop
            (:class:`armlab.diagrams.executed_motion.TrackingConfig`).
        seed: GA and NLP starts.
        workers: GA processes.
        generations: GA generations (default :data:`GA_GENERATIONS`).
        population: GA population (default :data:`GA_POPULATION`).
        tol_fun: GA stall tolerance, relative (default the seed's TolFun, 1e-6).
        starts: NLP starts (default 8).
        es: :class:`~armlab.experiments.energy_optimize.ESSettings`.

    Raises:
        ArmlabInputError: an unknown method or a bad ES design.
    """

    method: str = "es"
    setup: EnergySetup = field(default_factory=EnergySetup)
    plant: PlantConfig = field(default_factory=PlantConfig)
    tracking: TrackingConfig = field(default_factory=TrackingConfig)
    seed: int = 0
    workers: int = 1
    generations: int | None = None
    population: int | None = None
    tol_fun: float | None = None
    starts: int | None = None
    es: ESSettings = field(default_factory=ESSettings)

    def __post_init__(self):
        if self.method not in METHODS:
            raise ArmlabInputError(f"unknown on-plant method {self.method!r}: choose one of "
                                   f"{', '.join(METHODS)}")
        if self.method == "es":
            self.es.check()

    def motion(self) -> ExecutedMotion:
        """The executed motion of this config (the arm must be a Baxter)."""
        s = self.setup
        self.setup.cost()  # the arm check (the S-curve is Baxter's)
        return ExecutedMotion(self.plant, self.tracking, s.arm, s.options,
                              duration=s.N * s.dt)


def executed_record(motion: ExecutedMotion, B, model_cost, oracle=None) -> dict:
    """Energies of the motion of B: measured on the plant, the true one, the seed's
    model's and (with ``oracle``) the friction-aware model's; tracking and saturation."""
    r = motion.run(B, bounded=False)
    out = {"plant_energy_J": finite_or_none(r.energy_J),
           "plant_true_energy_J": finite_or_none(r.true_energy_J),
           "model_energy_J": model_cost.energy(B, bounded=False),
           "tracking_max_abs_error_rad": finite_or_none(r.tracking_max_abs_error_rad),
           "saturated": r.saturated, "saturated_fraction": r.saturated_fraction,
           "status": r.status}
    if oracle is not None:
        out["oracle_energy_J"] = oracle.energy(B, bounded=False)
    return out


def noise_tolerance(motion: ExecutedMotion, B0, window: int, repeats: int = NOISE_REPEATS):
    """(tol_E, sigma_E, E mean, motions): the stopping tolerance for a noisy plant."""
    if motion.plant_config.noise == 0.0:
        return DEFAULT_TOL_E, 0.0, None, 0
    E = np.array([motion.run(B0, key=(STREAM_REPEAT, r)).energy_J for r in range(repeats)])
    sigma = float(E.std(ddof=1))
    return (max(DEFAULT_TOL_E, 2.0 * sigma * math.sqrt(2.0 / window) / float(E.mean())),
            sigma, float(E.mean()), repeats)


def probe_width(sigma_E: float, curvature: float, a_dither: float, a_max: float) -> float:
    """Half-width a (ln B) of the design probes that measure the curvature behind ES's gain.

    The curvature is a second difference (E(u + a) - 2 E(u) + E(u - a)) / a^2: with
    independent noise sigma_E on each motion its noise is sqrt(6) sigma_E / a^2. The
    width is the narrowest that brings it down to rho = :data:`CURVATURE_NOISE_FRACTION`
    of the curvature signal c: a = (sqrt(6) sigma_E / (rho c))^(1/2), clipped to the
    dither amplitude below (the noise-free design: sigma_E = 0 gives ``a_dither``
    itself) and to ``a_max`` above (probes about B0 inside the box, the range the
    estimate travels; beyond it the quadratic's curvature is no longer the map's).
    No measurable curvature (c <= 0): ``a_max``.
    """
    if sigma_E <= 0.0:
        return a_dither
    if not (curvature > 0.0 and math.isfinite(curvature)):
        return max(a_dither, a_max)
    a = math.sqrt(math.sqrt(6.0) * sigma_E / (CURVATURE_NOISE_FRACTION * curvature))
    return max(a_dither, min(a, a_max))


def design_scales(fn, B0, lo, hi, a: float, sigma_E: float):
    """(MapScales, probe width, pilot curvature or None): the map's scales at B0 for the
    gain; with noise, a pilot at the widest probe measures the curvature signal
    that :func:`probe_width` needs (its motions are counted in the scales')."""
    if sigma_E <= 0.0:
        return estimate_map_scales(fn, B0, lo, hi, a, "log"), a, None
    u0, ulo, uhi = np.log(B0), np.log(lo), np.log(hi)
    a_max = float(np.min(np.minimum(u0 - ulo, uhi - u0)))
    pilot = estimate_map_scales(fn, B0, lo, hi, max(a, a_max), "log")
    probe_a = probe_width(sigma_E, pilot.curvature_scale, a, a_max)
    if probe_a == max(a, a_max):
        return pilot, probe_a, pilot.curvature_scale
    scales = estimate_map_scales(fn, B0, lo, hi, probe_a, "log")
    scales.evaluations += pilot.evaluations
    return scales, probe_a, pilot.curvature_scale


def es_on_plant(motion: ExecutedMotion, settings: ESSettings = ESSettings(), progress=None):
    """ES on the executed motion from the nominal B; returns (B, record, histories).

    With noise, the design's probes are run as evaluations ``(STREAM_DESIGN, j)`` in
    order and iteration l as ``(STREAM_ES, l)`` (:mod:`armlab.diagrams.executed_motion`).
    """
    kw = settings.design_kwargs()
    if kw["scheme"] == "plain":
        raise ArmlabInputError("ES on the plant uses the averaged or newton scheme (the "
                               "plain one sets its gain from the model's gradient)")
    B0 = normalize(motion.trajectory.B)
    lo, hi = normalize(B_MIN), normalize(B_MAX)
    probes = iter(range(1 << 62))

    def fn(Bn):
        return motion.energy(denormalize(Bn), key=(STREAM_DESIGN, next(probes)))

    start = time.perf_counter()
    a = kw["a"] or DEFAULT_AMPLITUDE["averaged"]
    # the window depends on the dither frequencies only (any gain will do here)
    window = es_design_for(B0, lo, hi, None, **{**kw, "kappa": 1.0}).window
    tol_E, sigma_E, _, repeats = noise_tolerance(motion, motion.trajectory.B, window)
    scales, probe_a, pilot_c = design_scales(fn, B0, lo, hi, a, sigma_E)
    design = es_design_for(B0, lo, hi, scales, tol_E=tol_E, settle=sigma_E > 0, **kw)
    block = ExecutedEnergyBlock(motion)
    r = run_es(design, block, progress)
    wall = time.perf_counter() - start
    design_evals = design.design_evaluations + repeats
    rec = {"iterations": r.iterations, "es_evaluations": r.evaluations,
           "design_evaluations": design_evals, "stopped_by": r.stopped,
           "running_mean_energy_J": finite_or_none(float(r.history_mean[-1])),
           "es_design": design.describe(), "es_scheme": kw["scheme"],
           "kappa": float(design.averaged_gain()[0]), "gain_adaptation": r.gain_adaptation,
           "settling": r.settling,
           "tol_E": tol_E, "cost_noise_sigma_J": sigma_E, "probe_amplitude": probe_a,
           "pilot_curvature_J": pilot_c, "simulation": r.outcome,
           "evaluations": r.evaluations + design_evals, "wall_s": wall}
    hist = {"E": r.history_E, "mean": r.history_mean, "B_hat": r.history_B_hat,
            "window": design.window, "lower": lo, "upper": hi}
    return denormalize(r.B_hat), rec, hist


def ga_on_plant(motion: ExecutedMotion, config: OnPlantConfig, progress=None):
    """The GA on the executed energy (J); returns (B in 1/s^C_i, record, histories)."""
    tol_fun = ga.TOL_FUN if config.tol_fun is None else config.tol_fun
    r = ga.run_ga_core(motion, seed=config.seed, population=config.population or GA_POPULATION,
                       generations=config.generations or GA_GENERATIONS,
                       workers=config.workers, progress=progress, tol_fun=tol_fun)
    rec = {"generations": r["generations"], "population": r["population"],
           "workers": config.workers, "stopped_by": r["stopped_by"],
           "best_history_J": r["best_history"].tolist(),
           "settings": ga.settings(1, tol_fun), "evaluations": r["evaluations"],
           "wall_s": r["wall_s"]}
    hist = {"best": r["best_history"], "mean": r["mean_history"], "best_B": r["best_B_history"]}
    return r["B"], rec, hist


def nlp_on_model(model_cost, seed: int = 0, starts: int | None = None):
    """SNOPT on the seed's model (2.24), B*_model; returns (B in 1/s^C_i, record, {})."""
    r = solve_nlp(model_cost, seed=seed, starts=starts or 8)
    rec = {"solver": r["solver"], "starts": len(r["runs"]),
           "distinct_minima_J": r["distinct_minima_J"], "evaluations": r["evaluations"],
           "wall_s": r["wall_s"], "optimized": "the seed's model (2.24), then executed"}
    return r["B"], rec, {}


@dataclass
class OnPlantResult(Result):
    """The optimum on the plant.

    Attributes:
        B: the optimal rates of (2.9), 1/s^C_i.
        record: the JSON record (energies in J measured on the plant and by the model,
            ``saving_pct``, tracking error in rad, saturation, the plant).
        histories: the convergence histories behind the figures.
        motion: the executed motion it was found on.
    """

    B: np.ndarray
    record: dict
    histories: dict
    motion: ExecutedMotion

    def figures(self) -> dict:
        """The method's convergence figures (ES: B_n and energy; GA: energy)."""
        h, m = self.histories, self.method
        if m == "es":
            it = np.arange(len(h["E"]))
            return {"B": figs.plot_B_history(it, h["B_hat"], (h["lower"], h["upper"]),
                                             "ES on the plant: B_n estimates"),
                    "energy": figs.plot_energy_history(
                        it, {"E(l) (executed)": h["E"],
                             f"running mean ({h['window']} it.)": h["mean"]},
                        "ES on the plant: measured energy")}
        if m == "ga":
            g = np.arange(1, len(h["best"]) + 1)
            return {"energy": figs.plot_energy_history(
                g, {"best": h["best"], "population mean": h["mean"]},
                "GA on the plant: measured energy", "generation")}
        return {}

    def write_replay(self, path):
        """HTML replay: the executed optimal motion, the executed nominal as a ghost."""
        from armlab.figures.replay import arm_replay_kwargs, write_replay_html

        opt = self.motion.run(self.B, record=True, bounded=False).logs
        nom = self.motion.run(self.motion.trajectory.B, record=True).logs
        k = min(len(opt["t"]), len(nom["t"]))
        step = max(1, int(round(0.01 / self.motion.tracking.period)))
        return write_replay_html(path, opt["t"][:k:step], opt["q"][:k:step],
                                 q_des=nom["q"][:k:step],
                                 title=f"armlab energy optimize --on-plant --method "
                                       f"{self.method}: optimal (solid) vs nominal (ghost)",
                                 **arm_replay_kwargs(self.motion.arm))

    def write(self, out) -> dict:
        """``optimize_on_plant_<method>.json`` and its figures into folder ``out``;
        returns the file names by role."""
        return self.write_with_figures(out, f"optimize_on_plant_{self.method}",
                                       self.figures())


def run_optimize_on_plant(config: OnPlantConfig = OnPlantConfig(),
                          progress: Callable[[int], None] | None = None) -> OnPlantResult:
    """Minimize the executed energy by ``config.method`` (module docstring).

    The record has the keys of ``armlab energy optimize`` (``energy_J``,
    ``nominal_energy_J`` and ``saving_pct`` measured on the plant) plus
    ``plant_energy_J``, ``plant_true_energy_J``, ``model_energy_J`` (the seed's model
    at B), ``tracking_max_abs_error_rad``, ``saturated`` and the plant's description.
    """
    motion = config.motion()
    model_cost = config.setup.cost()
    motion.energy(motion.trajectory.B)  # load the compiled kernels before the clock
    model_cost.energy(model_cost.trajectory.B)
    runner = {"es": lambda: es_on_plant(motion, config.es, progress),
              "ga": lambda: ga_on_plant(motion, config, progress),
              "nlp": lambda: nlp_on_model(model_cost, config.seed, config.starts)}[config.method]
    B, extra, hist = runner()
    evaluations, wall = extra.pop("evaluations"), extra.pop("wall_s")
    rec = optimizer_result(config.method, model_cost, B, evaluations, wall, config.seed, **extra)
    here = executed_record(motion, B, model_cost)
    nominal = executed_record(motion, motion.trajectory.B, model_cost)
    rec.update(model_nominal_energy_J=rec["nominal_energy_J"],
               model_saving_pct=rec["saving_pct"], **here)
    E, E0 = here["plant_energy_J"], nominal["plant_energy_J"]
    rec.update(energy_J=E, nominal_energy_J=E0,
               saving_pct=None if E is None or E0 is None else 100.0 * (E0 - E) / E0,
               nominal_tracking_max_abs_error_rad=nominal["tracking_max_abs_error_rad"],
               on_plant=True, plant=motion.describe(), model_options=model_cost.options.describe(),
               arm=motion.arm)
    if config.plant.noise > 0:
        clean = ExecutedMotion(replace(config.plant, noise=0.0),
                               motion.tracking, motion.arm, config.setup.options,
                               duration=motion.duration)
        rec["plant_noise_free_energy_J"] = finite_or_none(clean.energy(B, bounded=False))
    return OnPlantResult(np.asarray(B, float), rec, hist, motion)
