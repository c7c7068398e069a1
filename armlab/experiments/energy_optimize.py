"""Energy-optimal S-curve motions (2.24): min E(B) over the box (2.15)-(2.16) by
extremum seeking (2.26)-(2.30), the genetic algorithm, GA islands or SNOPT/IPOPT."""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from armlab.simulation.extremum_seeking import run_es
from armlab.errors import ArmlabInputError
from armlab.experiments.energy_setup import EnergySetup
from armlab.experiments.result import Result
from armlab.figures.replay import arm_replay_kwargs, write_replay_html
from armlab.optimization import figures as figs
from armlab.optimization import ga
from armlab.optimization.es_design import DEFAULT_AMPLITUDE
from armlab.optimization.es_gain import MapScales
from armlab.optimization.extremum_seeking import (
    DEFAULT_H,
    DEFAULT_MAX_ITERATIONS,
    DEFAULT_SIGMA,
    es_design_for,
    estimate_map_scales,
)
from armlab.optimization.nlp import effort_peaks, limit_bounds, solve_nlp
from armlab.optimization.results import optimizer_result, smoothness
from armlab.optimization.trajectory import B_MAX, B_MIN, denormalize, normalize

METHODS = ("es", "ga", "ga-islands", "nlp")
ES_SCHEMES = ("averaged", "plain", "newton")


@dataclass(frozen=True)
class ESSettings:
    """Extremum-seeking design choices of the loop (2.26)-(2.30) (defaults: the
    documented averaged design).

    Attributes:
        scheme: ``"averaged"``, ``"plain"`` (Fig. 2.7 as printed) or ``"newton"``.
        amplitude: dither amplitude a in the scheme's coordinates (``averaged``: u =
            ln B, dimensionless, default 0.05; ``plain``: normalized B_n = 1e4 B of
            (2.25), default 10).
        gain: averaged gain kappa (eps K = kappa / |W|), dimensionless; default from
            the design rule.
        sigma: time-scale separation, dither amplitudes of motion per iteration
            (default 0.35).
        h: pole of the washout W(z) = (z - 1)/(z + h), 0 < h < 1.
        phases: demodulation phases, rad (default -arg W(e^{j omega})).
        max_iterations: iteration cap (default 8000).
    """

    scheme: str = "averaged"
    amplitude: float | None = None
    gain: float | None = None
    sigma: float | None = None
    h: float | None = None
    phases: tuple | None = None
    max_iterations: int | None = None

    def design_kwargs(self) -> dict:
        """Keyword arguments of :func:`armlab.optimization.es_gain.es_design_for`.

        Raises:
            ArmlabInputError: an unknown scheme.
        """
        if self.scheme not in ES_SCHEMES:
            raise ArmlabInputError(f"unknown ES scheme {self.scheme!r}; choose from "
                                   f"{', '.join(ES_SCHEMES)}")
        return {"scheme": self.scheme, "a": self.amplitude,
                "h": DEFAULT_H if self.h is None else self.h,
                "sigma": DEFAULT_SIGMA if self.sigma is None else self.sigma,
                "kappa": self.gain, "phases": self.phases,
                "max_iterations": self.max_iterations or DEFAULT_MAX_ITERATIONS}

    def check(self) -> None:
        """Build the design once with placeholder scales: every check runs now, before
        any evaluation (a bad design costs one line)."""
        placeholder = MapScales(np.ones(7), np.ones(7), 1.0, 0)
        es_design_for(normalize(B_MIN + B_MAX) / 2, normalize(B_MIN), normalize(B_MAX),
                      placeholder, gradient_scale=1.0 if self.scheme == "plain" else None,
                      **self.design_kwargs())


@dataclass(frozen=True)
class OptimizeConfig:
    """Minimize the energy (2.24): min E(B) over the box (2.15)-(2.16).

    Attributes:
        method: ``"es"`` (extremum seeking, (2.26)-(2.30)), ``"ga"``, ``"ga-islands"``
            or ``"nlp"`` (SNOPT/IPOPT multi-start).
        setup: arm, model and samples.
        seed: random seed (GA, NLP starts).
        workers: processes evaluating the GA population.
        generations: GA generations (default: the seed's 400).
        population: GA population (default: the seed's 200).
        tol_fun: GA stall tolerance on the best energy, relative (default: the seed's
            1e-6).
        starts: NLP multi-start count (default 8).
        solver: ``"snopt"`` or ``"ipopt"``.
        limits: add the URDF effort (N m) and velocity (rad/s) limits as NLP
            constraints.
        es: :class:`ESSettings`.
    """

    method: str = "es"
    setup: EnergySetup = field(default_factory=EnergySetup)
    seed: int = 0
    workers: int = 1
    generations: int | None = None
    population: int | None = None
    tol_fun: float | None = None
    starts: int | None = None
    solver: str = "snopt"
    limits: bool = False
    es: ESSettings = field(default_factory=ESSettings)

    def __post_init__(self):
        if self.method not in METHODS:
            raise ArmlabInputError(f"unknown method {self.method!r}: choose one of "
                                   f"{', '.join(METHODS)}")
        if self.method == "es":
            self.es.check()


@dataclass
class OptimizeResult(Result):
    """The optimum and how it was found.

    Attributes:
        B: the optimal rates of (2.9), 1/s^C_i.
        energy_J: E(B) of (2.13), J.
        record: the JSON record (``saving_pct`` against the nominal motion,
            ``evaluations``, wall time in s, the method's settings, smoothness).
        histories: the convergence histories behind the figures.
        reports: sampled torques of the nominal and the optimal motion
            (:class:`armlab.optimization.energy.EnergyReport`).
    """

    B: np.ndarray
    energy_J: float
    record: dict
    histories: dict
    reports: dict

    def figures(self) -> dict:
        """The method's convergence figures (Figs. 2.8-2.12) as matplotlib figures."""
        h, m = self.histories, self.method
        out = {}
        if m == "es":
            it = np.arange(len(h["E"]))
            out["B"] = figs.plot_B_history(it, h["B_hat"], (h["lower"], h["upper"]),
                                           "ES: B_n estimates (Fig. 2.8)")
            out["energy"] = figs.plot_energy_history(
                it, {"E(l) (probe)": h["E"], f"running mean ({h['window']} it.)": h["mean"]},
                "ES: energy (Fig. 2.10)")
        elif m.startswith("ga"):
            gens = np.arange(1, len(h["best"]) + 1)
            out["B"] = figs.plot_B_history(gens, h["best_B"], (normalize(B_MIN), normalize(B_MAX)),
                                           f"{m}: best B_n per generation (Fig. 2.9)",
                                           "generation")
            out["energy"] = figs.plot_energy_history(
                gens, {"best": h["best"], "population mean": h["mean"]},
                f"{m}: energy (Fig. 2.11)", "generation")
        out["paths"] = figs.plot_paths(self.reports)
        out["torques"] = figs.plot_torques(self.reports)
        return out

    def write_replay(self, path: str | Path):
        """An HTML replay of the optimal motion, the nominal one as a ghost.

        Returns:
            The page's :class:`~armlab.figures.replay.ReplayInfo`.
        """

        opt, nom = self.reports[next(k for k in self.reports if k != "nominal")], \
            self.reports["nominal"]
        return write_replay_html(path, opt.t, opt.q, q_des=nom.q,
                                 title=f"armlab energy optimize --method {self.method}: "
                                       "optimal (solid) vs nominal (ghost)",
                                 **arm_replay_kwargs(self.record.get("arm", "right")))

    def write(self, out: str | Path) -> dict:
        """``optimize_<method>.json`` (timings apart) and its PNG figures into folder
        ``out``; returns the file names by role."""
        return self.write_with_figures(out, f"optimize_{self.method}", self.figures())


def _optimize_es(config: OptimizeConfig, cost, progress):
    kw = config.es.design_kwargs()
    B0 = cost.trajectory.B
    lo, hi = normalize(B_MIN), normalize(B_MAX)

    def fn(Bn):
        return cost.energy(denormalize(Bn))

    cost.energy(B0)  # load the compiled kernel (~0.5 s once per process) before the clock
    start = time.perf_counter()
    if kw["scheme"] == "plain":
        # the first implementation's rule: the model's exact gradient at B0 sets the gain
        _, g0 = cost.gradient(B0)
        scale = float(np.max(np.abs(denormalize(g0))))  # dE/dB_n, J per normalized unit
        design = es_design_for(normalize(B0), lo, hi, gradient_scale=scale, **kw)
    else:
        # the averaged/newton schemes measure the map's curvature at B0 with 2n + 1 probes
        a = kw["a"] or DEFAULT_AMPLITUDE["averaged"]
        scales = estimate_map_scales(fn, normalize(B0), lo, hi, a, "log")
        scale = scales.gradient_scale
        design = es_design_for(normalize(B0), lo, hi, scales, **kw)
    r = run_es(design, fn, progress)
    wall = time.perf_counter() - start
    B = denormalize(r.B_hat)
    result = optimizer_result(
        "es", cost, B, r.evaluations + design.design_evaluations, wall, config.seed,
        iterations=r.iterations, es_evaluations=r.evaluations,
        design_evaluations=design.design_evaluations, stopped_by=r.stopped,
        running_mean_energy_J=float(r.history_mean[-1]),
        es_design=design.describe(), es_scheme=kw["scheme"],
        gradient_scale_at_B0=scale, kappa=float(design.averaged_gain()[0]),
        gain_adaptation=r.gain_adaptation, simulation=r.outcome)
    hist = {"E": r.history_E, "mean": r.history_mean, "B_hat": r.history_B_hat,
            "window": design.window, "lower": lo, "upper": hi}
    return B, result, hist, {"nominal": cost.report(), "ES optimum": cost.report(B)}


def _optimize_ga(config: OptimizeConfig, cost, progress):

    islands = ga.ISLANDS if config.method == "ga-islands" else 1
    tol_fun = ga.TOL_FUN if config.tol_fun is None else config.tol_fun
    r = ga.run_ga_core(cost, seed=config.seed, population=config.population or 200,
                       generations=config.generations or 400, islands=islands,
                       workers=config.workers, progress=progress, tol_fun=tol_fun)
    result = optimizer_result(
        config.method, cost, r["B"], r["evaluations"], r["wall_s"], config.seed,
        generations=r["generations"], population=r["population"], islands=islands,
        workers=config.workers, stopped_by=r["stopped_by"],
        best_history_J=r["best_history"].tolist(), settings=ga.settings(islands, tol_fun))
    hist = {"best": r["best_history"], "mean": r["mean_history"],
            "best_B": r["best_B_history"]}
    return r["B"], result, hist, {"nominal": cost.report(),
                                  f"{config.method} optimum": cost.report(r["B"])}


def _optimize_nlp(config: OptimizeConfig, cost, progress):

    r = solve_nlp(cost, seed=config.seed, starts=config.starts or 8, solver=config.solver,
                  limits=config.limits)
    result = optimizer_result("nlp", cost, r["B"], r["evaluations"], r["wall_s"], config.seed,
                              solver=r["solver"], starts=len(r["runs"]), runs=r["runs"],
                              distinct_minima_J=r["distinct_minima_J"],
                              limits_as_constraints=r["limits"],
                              limit_bounds=limit_bounds(cost))
    if r["limits"]:
        result["effort_peak_fraction"] = effort_peaks(cost, r["B"])[0].tolist()
    return r["B"], result, {}, {"nominal": cost.report(),
                                "NLP optimum": cost.report(r["B"], bounded=False)}


def run_optimize(config: OptimizeConfig = OptimizeConfig(),
                 progress: Callable[[int], None] | None = None) -> OptimizeResult:
    """Minimize E(B) of (2.13) over (2.15)-(2.16) by ``config.method`` (2.24).

    Args:
        config: the method and its settings.
        progress: optional callback with the iterations (ES) or generations (GA) done.

    Returns:
        The optimum, its energy in J and the convergence record.
    """
    cost = config.setup.cost()
    runner = {"es": _optimize_es, "ga": _optimize_ga, "ga-islands": _optimize_ga,
              "nlp": _optimize_nlp}[config.method]
    B, result, hist, reports = runner(config, cost, progress)
    result["model_options"] = cost.options.describe()
    result["arm"] = cost.arm
    result["smoothness"] = {"nominal": smoothness(cost, cost.trajectory.B),
                            "optimal": smoothness(cost, np.asarray(result["B"]))}
    return OptimizeResult(np.asarray(B, dtype=float), float(result["energy_J"]), result,
                          hist, reports)
