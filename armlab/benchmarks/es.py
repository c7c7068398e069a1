"""``armlab bench es``: extremum seeking on the energy map (2.24) to convergence.

Reports, in one run: the ES design's iterations, evaluations (design probes
included), wall time (probes + diagram + simulation, best of ``--repeat``), the energy
at the estimate against SNOPT's optimum (the reference), the Drake simulator's cost
per ES iteration beside the cost evaluation's; with ``--ga`` the GA with the seed's
settings (population 200, 400 generations, TolFun 1e-6 stall rule, ``--workers``) and
the GA/ES wall-time ratio; with ``--ablation`` one run of each design variant
(what each element of the averaged scheme buys).
"""

from __future__ import annotations

import time

import numpy as np

from armlab.benchmarks import Option

NAME = "es"
HELP = "ES on the energy map: iterations, wall, gap to the NLP optimum; GA/ES ratio; ablation"


OPTIONS = (
    Option("--repeat", 3, "positive_int", "ES runs, best wall kept (3)"),
    Option("--ga", False, "flag", "also run the GA with the seed's settings and report GA/ES"),
    Option("--ga-repeat", 1, "positive_int", "GA runs, best kept (1)"),
    Option("--workers", 2, "positive_int", "GA workers (2)"),
    Option("--ablation", False, "flag", "one run of each design variant (about 25 s)"),
    Option("--no-spring", False, "flag", "the model without S1 spring"),
    Option("--random-starts", 0, "nonnegative_int",
           "also run the default design from N seeded random B0 (log-uniform in the box; "
           "ES is a local method)", metavar="N"),
    Option("--map", "energy", "choice",
           "the map: energy (2.24) in the box (2.15)-(2.16), or time-energy (2.63), gamma = "
           "5, t_f by (2.64) or by settling, on the guard box",
           choices=("energy", "te-fit", "te-settle")),
    Option("--on-plant", False, "flag",
           "ES on the executed motion (armlab.benchmarks.es_on_plant) instead of the map"),
    Option("--friction", "0.5,0.3", "str", "with --on-plant: viscous,Coulomb friction",
           metavar="V,C"),
    Option("--payload", "0", "str", "with --on-plant: payload, kg", metavar="KG"),
    Option("--noise", "0", "str", "with --on-plant: velocity noise, rad/s", metavar="SIGMA"),
)


def _variants():
    """(label, keyword arguments of es_design_for, how the gain scale is measured)."""
    return [
        ("averaged (default)", {}, "probes"),
        ("plain: Fig. 2.7, fixed gain, u = B_n (the first implementation)",
         {"scheme": "plain"}, "model gradient"),
        ("plain in u = ln B (a = 0.05)", {"scheme": "plain", "coordinates": "log", "a": 0.05},
         "probes"),
        ("averaged without period averaging (mu_max = 2)", {"averaging": "none"}, "probes"),
        ("averaged without the rate limit", {"rate_limit": False}, "probes"),
        ("averaged without gain adaptation", {"adapt": None}, "probes"),
        ("averaged, center projection", {"projection": "center"}, "probes"),
        ("averaged in u = B_n (a = 10)", {"coordinates": "linear", "a": 10.0}, "probes"),
        ("averaged, plain frequencies (P = 100)",
         {"b": (0.36, 0.40, 0.44, 0.48, 0.54, 0.60, 0.64)}, "probes"),
        ("newton (diagonal, P = 92)", {"scheme": "newton"}, "probes"),
        ("averaged, dither x 0.9 at every gain cut", {"dither_cut": 0.9}, "probes"),
    ]


class _Map:
    """The map B_n -> J, its box, the start and the model gradient at the start."""

    def __init__(self, cost, which: str = "energy"):
        from armlab.optimization.time_energy import GUARD, TimeEnergy
        from armlab.optimization.trajectory import B_MAX, B_MIN, denormalize, normalize

        self.which = which
        self.B0 = normalize(cost.trajectory.B)
        if which == "energy":
            self.lo, self.hi = normalize(B_MIN), normalize(B_MAX)
            self.fn = lambda Bn: cost.energy(denormalize(Bn))
            self.grad = lambda B: cost.gradient(B)[1]
            self.te = None
        else:
            self.te = TimeEnergy(cost, 5.0, "fit" if which == "te-fit" else "settle")
            self.lo, self.hi = np.full(7, GUARD[0]), np.full(7, GUARD[1])
            self.fn = lambda Bn: self.te.value(denormalize(Bn))
            self.grad = lambda B: self.te.value_and_gradient(B)[1]
        self.B0_physical = cost.trajectory.B


def run_variant(m: _Map, kw, scale_from="probes", B0=None) -> dict:
    """Design (probes counted) and run one ES variant; wall time covers both."""
    from armlab.simulation.extremum_seeking import run_es
    from armlab.optimization.extremum_seeking import es_design_for, estimate_map_scales

    kw = dict(kw, max_iterations=8000)
    B0 = m.B0 if B0 is None else B0
    start = time.perf_counter()
    if scale_from == "model gradient":
        g0 = m.grad(m.B0_physical)
        design = es_design_for(B0, m.lo, m.hi, gradient_scale=float(np.max(np.abs(g0))) * 1e-4,
                               **kw)
    else:
        coords = kw.get("coordinates", "linear" if kw.get("scheme") == "plain" else "log")
        a = kw.get("a", 10.0 if coords == "linear" else 0.05)
        scales = estimate_map_scales(m.fn, B0, m.lo, m.hi, a, coords)
        design = es_design_for(B0, m.lo, m.hi, scales, **kw)
    r = run_es(design, m.fn)
    wall = time.perf_counter() - start
    return {"iterations": r.iterations, "evaluations": r.evaluations + design.design_evaluations,
            "stopped_by": r.stopped, "wall_s": wall, "value": m.fn(r.B_hat),
            "running_mean": float(r.history_mean[-1]), "B_normalized": r.B_hat.tolist(),
            "gain_adaptation": r.gain_adaptation, "kappa": design.notes.get("kappa")}


def simulator_overhead_ms(iterations: int = 2000) -> float:
    """Per-iteration cost of the ES diagram itself (Drake stepping, the ES update, the
    ports and the four loggers), measured with a map that costs ~5 us."""
    from armlab.simulation.extremum_seeking import run_es
    from armlab.optimization.extremum_seeking import MapScales, es_design_for
    from armlab.optimization.trajectory import B_MAX, B_MIN, normalize

    target = normalize(B_MAX) * 0.5

    def cheap(Bn):
        return float(np.sum((Bn - target) ** 2)) * 1e-6

    d = es_design_for(normalize(B_MIN) * 2, normalize(B_MIN), normalize(B_MAX),
                      MapScales(np.ones(7), np.ones(7), 0.0, 0), max_iterations=iterations,
                      tol_E=-1.0)
    n = 2000
    t = time.perf_counter()
    for _ in range(n):
        cheap(target)
    per_map = (time.perf_counter() - t) / n
    best = min(run_es(d, cheap).wall_s for _ in range(3))
    return 1e3 * (best / iterations - per_map)


def _reference(cost, m: _Map) -> dict:
    """SNOPT's optimum: multi-start (energy: 8 starts, as ``optimize --method nlp``;
    time-energy: the command's 6 starts plus one from the ES optimum, the best kept)."""
    from armlab.experiments.energy_time import optimize_time_energy
    from armlab.optimization.nlp import solve_nlp

    if m.which == "energy":
        r = solve_nlp(cost, seed=0, starts=8)
        return {"value": cost.energy(r["B"]), "wall_s": r["wall_s"], "B": r["B"].tolist()}
    r = optimize_time_energy(cost, 5.0, m.te.tf_model)
    best = min((r["nlp"], r["nlp_from_es"]), key=lambda x: x["time_energy"])
    return {"value": best["time_energy"], "wall_s": r["nlp_wall_s"], "B": best["B"],
            "label": best["label"], "multi_start_value": r["nlp"]["time_energy"]}


def run(repeat: int = 3, ga: bool = False, ga_repeat: int = 1, workers: int = 2,
        ablation: bool = False, no_spring: bool = False, random_starts: int = 0,
        map: str = "energy", on_plant: bool = False, friction: str = "0.5,0.3",
        payload: str = "0", noise: str = "0") -> dict:
    if on_plant:
        from armlab.benchmarks.es_on_plant import run_on_plant

        return run_on_plant(repeat, friction, payload, noise)
    from armlab.benchmarks import time_call
    from armlab.models.options import ModelOptions
    from armlab.optimization.energy import EnergyCost

    start = time.perf_counter()
    options = ModelOptions()
    if no_spring:
        options = options.with_(spring=None)
    cost = EnergyCost(options)
    B = cost.trajectory.B
    cost.energy(B)
    cost.gradient(B)
    m = _Map(cost, map)
    ref = _reference(cost, m)
    runs = [run_variant(m, {}) for _ in range(max(1, repeat))]
    best = min(runs, key=lambda r: r["wall_s"])
    out = {"map": map, "spring": not no_spring, "reference": ref,
           "nominal_value": m.fn(m.B0), "es": best,
           "es_wall_s": best["wall_s"], "es_wall_s_runs": [r["wall_s"] for r in runs],
           "es_iterations": best["iterations"], "es_evaluations": best["evaluations"],
           "es_value": best["value"], "es_gap_to_reference": best["value"] - ref["value"],
           "energy_eval_ms": 1e3 * time_call(lambda: cost.energy(B), 5, min_time=0.2),
           "simulator_overhead_ms_per_iteration": simulator_overhead_ms(),
           "es_ms_per_iteration": 1e3 * best["wall_s"] / best["iterations"]}
    if ga and map == "energy":
        from armlab.optimization.ga import run_ga_core

        ga = [run_ga_core(cost, seed=0, population=200, generations=400, workers=workers)
              for _ in range(max(1, ga_repeat))]
        g = min(ga, key=lambda r: r["wall_s"])
        out["ga"] = {"wall_s": g["wall_s"], "evaluations": g["evaluations"],
                     "generations": g["generations"], "energy_J": g["energy_J"],
                     "stopped_by": g["stopped_by"], "workers": workers,
                     "wall_s_runs": [r["wall_s"] for r in ga]}
        out["ga_es_wall_ratio"] = g["wall_s"] / best["wall_s"]
        out["ga_es_ratio_target"] = 20.0
    if ablation:
        out["ablation"] = {label: {**run_variant(m, kw, how), "gain_scale_from": how}
                           for label, kw, how in _variants()}
        for r in out["ablation"].values():
            r["gap_to_reference"] = r["value"] - ref["value"]
    if random_starts > 0:
        rng = np.random.default_rng(0)
        starts = [np.exp(rng.uniform(np.log(m.lo), np.log(np.minimum(m.hi, 1390.0))))
                  for _ in range(random_starts)]
        rs = [run_variant(m, {}, B0=b0) for b0 in starts]
        out["random_starts"] = {"B0_normalized": [b.tolist() for b in starts],
                                "value": [r["value"] for r in rs],
                                "iterations": [r["iterations"] for r in rs],
                                "stopped_by": [r["stopped_by"] for r in rs],
                                "within_1e-3_of_reference": sum(
                                    abs(r["value"] - ref["value"]) <= 1e-3 for r in rs),
                                "within_1e-2_of_reference": sum(
                                    abs(r["value"] - ref["value"]) <= 1e-2 for r in rs)}
    out["targets"] = {"es_wall_s": 5.0}
    out["wall_s"] = time.perf_counter() - start
    return out
