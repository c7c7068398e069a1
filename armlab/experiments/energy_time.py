"""Time-energy optimization (2.63)-(2.64): TE(B) = E(B) + gamma t_f(B), with the seed's
fitted t_f and/or the trajectory's settling time, by ES and SNOPT."""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np
from pydrake.solvers import MathematicalProgram

from armlab.simulation.extremum_seeking import run_es
from armlab.errors import ArmlabInputError
from armlab.experiments.energy_setup import EnergySetup
from armlab.experiments.result import Result
from armlab.io import atomic_savefig, write_result_json
from armlab.optimization.es_design import DEFAULT_AMPLITUDE
from armlab.optimization.extremum_seeking import es_design_for, estimate_map_scales
from armlab.optimization.figures import plot_B_history, plot_energy_history, plot_paths
from armlab.optimization.nlp import (
    autodiff_cost,
    make_solver,
    solve_nlp,
    solver_options,
)
from armlab.optimization.results import SEED_FIGURES
from armlab.optimization.time_energy import (
    DEFAULT_TOL_DEG,
    GUARD,
    TF_MODELS,
    TimeEnergy,
)
from armlab.optimization.trajectory import denormalize, normalize


@dataclass(frozen=True)
class TimeEnergyConfig:
    """Time-energy optimization (2.63): min TE(B) = E(B) + gamma t_f(B).

    Attributes:
        gamma: weight of t_f in (2.63), J/s (default 5).
        tf_models: which t_f models, a subset of ("fit", "settle"): the seed's fit
            (2.64), or the time the slowest joint settles within ``tolerance_deg``.
        tolerance_deg: settling tolerance of every joint (the "settle" model), deg
            (default 0.5).
        setup: arm, model and samples.
    """

    gamma: float = 5.0
    tf_models: tuple = TF_MODELS
    tolerance_deg: float = DEFAULT_TOL_DEG
    setup: EnergySetup = field(default_factory=EnergySetup)

    def __post_init__(self):
        bad = [m for m in self.tf_models if m not in TF_MODELS]
        if bad or not self.tf_models:
            raise ArmlabInputError(f"unknown t_f model {bad[0] if bad else None!r}; choose "
                                   f"from {', '.join(TF_MODELS)}")


def _snopt_from(te, lo, hi):
    """``x0 -> (TE, x, success)``: SNOPT on (2.63) in normalized B from ``x0``."""
    slv = make_solver("snopt")

    def solve_from(x0):
        prog = MathematicalProgram()
        x = prog.NewContinuousVariables(7, "Bn")
        prog.AddBoundingBoxConstraint(lo, hi, x)

        def vg(xn, need_grad=True):
            B = denormalize(np.clip(xn, lo, hi))
            if not need_grad:
                return te.value(B), None
            v, g = te.value_and_gradient(B)
            return v, g * 1e-4

        prog.AddCost(lambda v: autodiff_cost(v, vg), vars=x)
        prog.SetInitialGuess(x, x0)
        res = slv.Solve(prog, solver_options=solver_options("snopt"))
        xs = np.clip(res.GetSolution(x), lo, hi)
        return te.value(denormalize(xs)), xs, bool(res.is_success())

    return solve_from


def _rows(te, gamma: float, B0, optima) -> tuple:
    """The nominal row (and at the seed's t_f = 8 s), and the ES, SNOPT and SNOPT-from-ES
    rows of ``optima`` with their savings against the nominal."""
    def row(B, label):
        E, tf = te.parts(B)
        rep = te.cost_for(tf).report(B, bounded=False)
        return {"label": label, "B": np.asarray(B).tolist(), "energy_J": E, "t_f_s": tf,
                "time_energy": E + gamma * tf,
                "limit_violations": rep.limit_violations}

    nominal = row(B0, "nominal")
    nominal_8s = dict(nominal, label="nominal (t_f = 8 s, as the seed)", t_f_s=8.0,
                      time_energy=nominal["energy_J"] + gamma * 8.0)
    rows = [row(B, label) for B, label in zip(optima, ("ES", "SNOPT", "SNOPT from ES"))]
    for rw in rows:
        rw["saving_pct_TE"] = 100 * (nominal["time_energy"] - rw["time_energy"]) / nominal[
            "time_energy"]
        rw["saving_pct_E"] = 100 * (nominal["energy_J"] - rw["energy_J"]) / nominal["energy_J"]
        rw["saving_pct_time"] = 100 * (nominal["t_f_s"] - rw["t_f_s"]) / nominal["t_f_s"]
        Bn = normalize(rw["B"])
        rw["on_guard_box"] = bool(np.any(np.isclose(Bn, GUARD[0])) or
                                  np.any(np.isclose(Bn, GUARD[1])))
    return (nominal, nominal_8s, *rows)


def optimize_time_energy(cost, gamma=5.0, tf_model="fit", tol_deg=DEFAULT_TOL_DEG,
                         seed=0, starts=6, progress=None, max_iterations=8000) -> dict:
    """ES (2.26)-(2.30) and SNOPT on (2.63); nominal and both optima with E and t_f.

    Args:
        cost: the energy cost (2.13) (:class:`armlab.optimization.energy.EnergyCost`).
        gamma: weight of t_f, J/s.
        tf_model: ``"fit"`` ((2.64)) or ``"settle"``.
        tol_deg: settling tolerance of the ``"settle"`` model, deg.
        seed: random seed of SNOPT's extra starts.
        starts: SNOPT starts (the nominal B and ``starts - 1`` random ones).
        progress: optional callback with the ES iterations done.
        max_iterations: ES iteration cap.

    Returns:
        The JSON rows (B in 1/s^C_i, E in J, t_f in s, TE in J) of the nominal motion,
        the ES optimum, SNOPT's and SNOPT started at the ES point, with the ES
        histories under ``es_history_*``.
    """
    te = TimeEnergy(cost, gamma, tf_model, tol_deg)
    B0 = cost.trajectory.B
    lo, hi = np.full(7, GUARD[0]), np.full(7, GUARD[1])
    # SNOPT multi-start (reference)
    rng = np.random.default_rng(seed)
    x0s = [normalize(B0)] + [np.exp(rng.uniform(np.log(50.0), np.log(3000.0), 7))
                             for _ in range(starts - 1)]
    solve_from = _snopt_from(te, lo, hi)
    t0 = time.perf_counter()

    runs = [solve_from(x0) for x0 in x0s]
    nlp_wall = time.perf_counter() - t0
    nlp_evals = te.evaluations
    _, best_x, _ = min(runs, key=lambda r: r[0])
    # ES from the nominal B: the averaged scheme in u = ln B on the guard box, its gain
    # from the map's curvature at B0 (2n + 1 probes, counted), adapted online
    def te_n(Bn):
        return te.value(denormalize(Bn))

    te.evaluations = 0
    t0 = time.perf_counter()
    scales = estimate_map_scales(te_n, normalize(B0), lo, hi, DEFAULT_AMPLITUDE["averaged"],
                                 "log")
    design = es_design_for(normalize(B0), lo, hi, scales, max_iterations=max_iterations)
    r = run_es(design, te_n, progress)
    es_wall = time.perf_counter() - t0
    es_evals = te.evaluations
    # SNOPT once more, started at the ES optimum: is the ES point a local minimum of the
    # (nonsmooth) TE map, or does a gradient method still descend from it?
    polish = solve_from(np.asarray(r.B_hat))

    nominal, nominal_8s, es_row, nlp_row, polish_row = _rows(
        te, gamma, B0, [denormalize(r.B_hat), denormalize(best_x), denormalize(polish[1])])
    return {"gamma": gamma, "tf_model": tf_model,
            "tolerance_deg": tol_deg if tf_model == "settle" else None,
            "nominal": nominal, "nominal_tf_8s": nominal_8s, "es": es_row, "nlp": nlp_row,
            "nlp_from_es": polish_row,
            "es_iterations": r.iterations, "es_evaluations": es_evals,
            "es_design_evaluations": design.design_evaluations, "es_wall_s": es_wall,
            "es_stopped_by": r.stopped, "es_gain_adaptation": r.gain_adaptation,
            "es_design": design.describe(),
            "es_running_mean": float(r.history_mean[-1]),
            "nlp_evaluations": nlp_evals, "nlp_wall_s": nlp_wall,
            "nlp_minima": sorted({round(v, 4) for v, _, _ in runs}),
            "es_history_B_hat": r.history_B_hat, "es_history_cost": r.history_E,
            "es_history_mean": r.history_mean}


@dataclass
class TimeEnergyResult(Result):
    """Per t_f model: nominal, ES and SNOPT optima, with the ES histories.

    Attributes:
        record: the JSON record: ``models`` (per t_f model, the rows of
            :func:`optimize_time_energy`), ``energy_optimum`` (t_f = 8 s), ``gamma``
            in J/s, the seed's figures, the wall time in s.
        histories: the ES histories behind the figures (Figs. 2.14, 2.16).
        reports: sampled torques of the nominal, energy-optimal and time-energy
            motions per model (Fig. 2.15).
    """

    record: dict
    histories: dict
    reports: dict


    def figures(self) -> dict:
        """Per t_f model: B_n and cost of the ES run, and the paths (Figs. 2.14-2.16),
        as matplotlib figures by name."""

        out = {}
        for m, h in self.histories.items():
            it = np.arange(len(h["cost"]))
            out[f"{m}_B"] = plot_B_history(it, h["B_hat"], None,
                                           f"Time-energy ES ({m} t_f): B_n (Fig. 2.14)")
            out[f"{m}_cost"] = plot_energy_history(
                it, {"TE(l)": h["cost"], "running mean": h["mean"]},
                f"Time-energy ES ({m} t_f): cost (2.63) (Fig. 2.16)", ylabel="TE")
            out[f"{m}_paths"] = plot_paths(self.reports[m],
                                           f"Time-energy paths ({m} t_f), Fig. 2.15")
        return out

    def write(self, out: str | Path) -> dict:
        """``time_energy.json`` and its figures into folder ``out``; returns the file
        names by role."""
        out = Path(out)
        files = {}
        for name, fig in self.figures().items():
            atomic_savefig(fig, out / f"time_energy_{name}.png", dpi=100)
            files[name] = f"time_energy_{name}.png"
        files["json"] = "time_energy.json"
        self.record["files"] = files
        write_result_json(out / "time_energy.json", self.record)
        return files


def run_time_energy(config: TimeEnergyConfig = TimeEnergyConfig(),
                    progress: Callable[[str, int], None] | None = None) -> TimeEnergyResult:
    """The energy optimum at t_f = 8 s (SNOPT), then (2.63) per t_f model.

    Args:
        config: gamma, the t_f models, the settling tolerance and the setup.
        progress: optional ``f(model, iteration)`` during each ES run.

    Raises:
        ArmlabInputError: gamma is negative or not finite, or the arm is not a Baxter.
    """

    cost = config.setup.cost()
    for m in config.tf_models:
        TimeEnergy(cost, config.gamma, m, config.tolerance_deg)  # checks gamma up front
    start = time.perf_counter()
    energy_opt = solve_nlp(cost, seed=0, starts=4)
    record = {"gamma": config.gamma, "spring": cost.options.spring is not None,
              "energy_optimum": {"B": energy_opt["B"].tolist(),
                                 "energy_J": cost.energy(energy_opt["B"]),
                                 "t_f_s": cost.N * cost.dt},
              "models": {}, "seed_figures": SEED_FIGURES["time_energy"]}
    histories, reports = {}, {}
    for m in config.tf_models:
        r = optimize_time_energy(
            cost, config.gamma, m, config.tolerance_deg,
            progress=None if progress is None else (lambda it, m=m: progress(m, it)))
        histories[m] = {"B_hat": r.pop("es_history_B_hat"), "cost": r.pop("es_history_cost"),
                        "mean": r.pop("es_history_mean")}
        record["models"][m] = r
        reports[m] = {"nominal": cost.report(),
                      "energy optimum": cost.report(energy_opt["B"]),
                      f"time-energy ({m})": cost.report(np.asarray(r["nlp"]["B"]),
                                                        bounded=False)}
    record["wall_s"] = time.perf_counter() - start
    return TimeEnergyResult(record, histories, reports)
