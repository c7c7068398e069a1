"""``armlab energy``: energy-optimal S-curve motions (seed Sec. 2.3-2.6)."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from armlab.cli import (
    add_json_flag,
    add_model_options,
    emit,
    float_list,
    model_options_from,
    nonnegative_int,
    positive_float,
    positive_int,
)


def _add_common(p) -> None:
    add_model_options(p, arms=("right", "left"))
    p.add_argument("--no-hand", action="store_true",
                   help="leave the hand link's mass out (the default; overrides --hand)")
    p.add_argument("--N", type=positive_int, default=800, metavar="N",
                   help="samples k = 0..N-1 (default 800)")
    p.add_argument("--dt", type=positive_float, default=0.01, metavar="DT",
                   help="sample time, s (default 0.01)")


def _nonnegative_float(text: str) -> float:
    import argparse
    import math

    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number >= 0, got {text!r}") from None
    if not math.isfinite(value) or value < 0:
        raise argparse.ArgumentTypeError(f"must be a finite number >= 0, got {text!r}")
    return value


def register(sub) -> None:
    p = sub.add_parser("energy", help="energy-optimal S-curve trajectories (Chapter 2)")
    esub = p.add_subparsers(dest="energy_command", metavar="SUBCOMMAND", parser_class=type(p))
    esub.required = True

    n = esub.add_parser("nominal", help="energy, per-joint breakdown and limits of a motion")
    _add_common(n)
    n.add_argument("--B", type=float_list, default=None, metavar="B1,...,B7",
                   help="rates B_i (default Table 2.6); must lie within (2.15)-(2.16)")
    n.add_argument("--out", default=None, metavar="DIR",
                   help="also write nominal.json and torques.png into DIR")
    add_json_flag(n)
    n.set_defaults(run=run_nominal)

    o = esub.add_parser("optimize", help="minimize E(B) by ES, GA, GA islands or NLP")
    _add_common(o)
    o.add_argument("--method", required=True, metavar="METHOD",
                   help="es | ga | ga-islands | nlp")
    o.add_argument("--seed", type=nonnegative_int, default=0, help="random seed (default 0)")
    o.add_argument("--workers", type=positive_int, default=1,
                   help="processes evaluating the GA population (default 1)")
    o.add_argument("--generations", type=positive_int, default=None,
                   help="GA generations (default 400, the seed's)")
    o.add_argument("--population", type=positive_int, default=None,
                   help="GA population (default 200, the seed's)")
    o.add_argument("--tol-fun", type=_nonnegative_float, default=None, metavar="TOL",
                   help="GA stall tolerance (default 1e-6, the seed's TolFun; 0 runs every "
                        "generation)")
    o.add_argument("--starts", type=positive_int, default=None,
                   help="NLP starts (default 8: nominal + 7 seeded random)")
    o.add_argument("--solver", default="snopt", choices=("snopt", "ipopt"),
                   help="NLP solver (default snopt)")
    o.add_argument("--limits", action="store_true",
                   help="NLP: add the URDF effort and velocity limits as constraints")
    o.add_argument("--es-scheme", default="averaged", choices=("averaged", "plain", "newton"),
                   help="ES scheme: averaged (period-averaged gradient, rate limit, adapted "
                        "gain, u = ln B; the default), plain (Fig. 2.7 as printed, fixed "
                        "gain, normalized B; the first implementation) or newton (averaged, "
                        "each gradient component divided by its online curvature estimate)")
    o.add_argument("--es-gain", type=positive_float, default=None, metavar="KAPPA",
                   help="ES averaged gain kappa, eps K = kappa/|W| (default: the design rule "
                        "of the scheme)")
    o.add_argument("--es-amplitude", type=positive_float, default=None, metavar="A",
                   help="ES dither amplitude in the scheme's coordinates (default 0.05 in ln B "
                        "for averaged, 10 in B_n for plain)")
    o.add_argument("--es-sigma", type=positive_float, default=None, metavar="SIGMA",
                   help="ES time-scale separation: at most SIGMA dither amplitudes of motion "
                        "per iteration (default 0.35)")
    o.add_argument("--es-h", type=float, default=None, metavar="H",
                   help="ES washout pole, 0 < h < 1 (default 0.5)")
    o.add_argument("--es-phases", type=float_list, default=None, metavar="P1,...,P7",
                   help="ES demodulation phases, rad (default: -arg W(e^jw))")
    o.add_argument("--es-max-iterations", type=positive_int, default=None,
                   help="ES iteration cap (default 8000)")
    o.add_argument("--out", default=None, metavar="DIR",
                   help="write optimize_<method>.json and the figures into DIR")
    add_json_flag(o)
    o.set_defaults(run=run_optimize)

    s = esub.add_parser("sensitivity", help="Sobol or Morris sensitivity of E over B_i, C_i")
    _add_common(s)
    s.add_argument("--method", default="sobol", metavar="METHOD", help="sobol | morris")
    s.add_argument("--samples", type=positive_int, default=None,
                   help="base samples (Sobol, default 256) or trajectories (Morris, default 64)")
    s.add_argument("--seed", type=nonnegative_int, default=0, help="random seed (default 0)")
    s.add_argument("--c-range", type=float_list, default=None, metavar="LO,HI",
                   help="bounds of every C_i (default 2.5,3.5)")
    s.add_argument("--out", default=None, metavar="DIR",
                   help="write sensitivity_<method>.json and .png into DIR")
    add_json_flag(s)
    s.set_defaults(run=run_sensitivity)

    t = esub.add_parser("time-energy", help="time-energy optimization (2.63)-(2.64)")
    _add_common(t)
    t.add_argument("--gamma", type=_nonnegative_float, default=5.0,
                   help="weight of t_f in (2.63), J/s (default 5)")
    t.add_argument("--tf-model", default="both", choices=("fit", "settle", "both"),
                   help="t_f from the seed's fit (2.64), from the trajectory's settling "
                        "time, or both (default)")
    t.add_argument("--tolerance-deg", type=positive_float, default=0.5,
                   help="settling tolerance of every joint, deg (default 0.5)")
    t.add_argument("--out", default=None, metavar="DIR",
                   help="write time_energy.json and figures into DIR")
    add_json_flag(t)
    t.set_defaults(run=run_time_energy)


def options_from(args):
    options = model_options_from(args)
    if getattr(args, "no_hand", False):
        options = options.with_(hand=False)
    return options


def make_cost(args):
    from armlab.optimization.energy import EnergyCost

    return EnergyCost(options_from(args), N=args.N, dt=args.dt, arm=args.arm)


def nominal_result(cost, B=None) -> dict:
    rep = cost.report(B)
    o = cost.options
    result = rep.as_dict()
    result.update({
        "B": (cost.trajectory.B if B is None else np.asarray(B, dtype=float)).tolist(),
        "spring": o.spring is not None,
        "hand": o.hand,
        "damping": o.damping,
        "gravity_mps2": o.gravity,
        "dt_s": cost.dt,
        "N": cost.N,
        "t_f_s": cost.N * cost.dt,
        "arm": cost.arm,
        "seed_energy_J": 45.34,
    })
    return result, rep


def run_nominal(args) -> int:
    from armlab.io import atomic_savefig, atomic_write_json
    from armlab.optimization.trajectory import check_B

    start = time.perf_counter()
    B = None if args.B is None else check_B(args.B, "--B")
    cost = make_cost(args)
    result, rep = nominal_result(cost, B)
    if args.out is not None:
        from armlab.optimization.figures import plot_torques

        out = Path(args.out)
        atomic_savefig(plot_torques({"nominal": rep}), out / "torques.png", dpi=110)
        atomic_write_json(out / "nominal.json", result)
        result["files"] = {"json": "nominal.json", "torques": "torques.png"}
    result["wall_s"] = time.perf_counter() - start
    joints = "  ".join(f"{k} {v:.3f}" for k, v in result["per_joint_J"].items())
    viol = result["limit_violations"]
    text = "\n".join([
        f"E = {result['energy_J']:.4f} J over t_f = {result['t_f_s']:g} s "
        f"(spring {'on' if result['spring'] else 'off'}, hand {'on' if result['hand'] else 'off'},"
        f" g = {result['gravity_mps2']} m/s^2; the seed's nominal: 45.34 J)",
        f"per joint (J): {joints}",
        (f"damping (reported apart): {result['damping_energy_J']:.4f} J dissipated, "
         f"E with damping {result['energy_with_damping_J']:.4f} J") if result["damping"] else
        "no joint damping (the seed's model)",
        "limits: " + ("all samples within the URDF effort, velocity and position limits"
                      if not viol else f"{len(viol)} violations (--json lists them)"),
    ])
    emit(args, result, text)
    return 0


METHODS = ("es", "ga", "ga-islands", "nlp")


def _progress(total, desc):
    """A tqdm bar on stderr when it is a terminal (silent in batch runs and tests)."""
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, disable=None, leave=False)


def run_optimize(args) -> int:
    from armlab.errors import ArmlabInputError

    if args.method not in METHODS:
        raise ArmlabInputError(f"unknown method {args.method!r}: choose one of "
                               f"{', '.join(METHODS)}")
    es_design = _es_design_args(args) if args.method == "es" else None
    cost = make_cost(args)
    runner = {"es": _optimize_es, "ga": _optimize_ga, "ga-islands": _optimize_ga,
              "nlp": _optimize_nlp}[args.method]
    result, figures = runner(args, cost, es_design)
    result["model_options"] = cost.options.describe()
    from armlab.optimization.results import smoothness

    result["smoothness"] = {"nominal": smoothness(cost, cost.trajectory.B),
                            "optimal": smoothness(cost, np.asarray(result["B"]))}
    if args.out is not None:
        _write(args.out, f"optimize_{args.method}", result, figures)
    text = "\n".join([
        f"{args.method}: E = {result['energy_J']:.4f} J (nominal {result['nominal_energy_J']:.4f} J,"
        f" saving {result['saving_pct']:.2f} %; the seed: 45.34 -> "
        f"{'36.527 (ES)' if args.method == 'es' else '36.631 (GA)'} J, "
        f"{'19.44' if args.method == 'es' else '19.21'} %)",
        f"B = {np.array2string(np.asarray(result['B']), precision=5)}",
        f"{result['evaluations']} evaluations, {result['wall_s']:.2f} s wall"
        f" (spring {'on' if result['spring'] else 'off'})"
        + (f"; {result['iterations']} iterations, stopped by the {result['stopped_by']}"
           if args.method == "es" else ""),
    ])
    emit(args, result, text)
    return 0


def _write(out_dir, stem, result, figures) -> None:
    from armlab.io import atomic_savefig, write_result_json

    out = Path(out_dir)
    files = {}
    for name, fig in figures.items():
        atomic_savefig(fig, out / f"{stem}_{name}.png", dpi=100)
        files[name] = f"{stem}_{name}.png"
    files["json"] = f"{stem}.json"
    result["files"] = files
    write_result_json(out / f"{stem}.json", result)


def _es_design_args(args):
    """Validate the ES options up front (a bad design costs one line, nothing runs)."""
    from armlab.optimization.extremum_seeking import (
        DEFAULT_H,
        DEFAULT_MAX_ITERATIONS,
        DEFAULT_SIGMA,
        MapScales,
        es_design_for,
    )
    from armlab.optimization.trajectory import B_MAX, B_MIN, normalize

    kw = {"scheme": args.es_scheme, "a": args.es_amplitude,
          "h": DEFAULT_H if args.es_h is None else args.es_h,
          "sigma": DEFAULT_SIGMA if args.es_sigma is None else args.es_sigma,
          "kappa": args.es_gain, "phases": args.es_phases,
          "max_iterations": args.es_max_iterations or DEFAULT_MAX_ITERATIONS}
    # build once with placeholder scales: every check runs now
    placeholder = MapScales(np.ones(7), np.ones(7), 1.0, 0)
    es_design_for(normalize(B_MIN + B_MAX) / 2, normalize(B_MIN), normalize(B_MAX), placeholder,
                  gradient_scale=1.0 if args.es_scheme == "plain" else None, **kw)
    return kw


def _optimize_es(args, cost, kw):
    from armlab.optimization.es_design import DEFAULT_AMPLITUDE
    from armlab.optimization.extremum_seeking import es_design_for, estimate_map_scales, run_es
    from armlab.optimization.figures import plot_B_history, plot_energy_history, plot_paths, \
        plot_torques
    from armlab.optimization.results import optimizer_result
    from armlab.optimization.trajectory import B_MAX, B_MIN, denormalize, normalize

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
    bar = _progress(design.max_iterations, "ES")
    last = [0]

    def progress(it):
        bar.update(it - last[0])
        last[0] = it

    r = run_es(design, fn, progress)
    wall = time.perf_counter() - start
    bar.close()
    B = denormalize(r.B_hat)
    window = design.window
    result = optimizer_result(
        "es", cost, B, r.evaluations + design.design_evaluations, wall, args.seed,
        iterations=r.iterations, es_evaluations=r.evaluations,
        design_evaluations=design.design_evaluations, stopped_by=r.stopped,
        running_mean_energy_J=float(r.history_mean[-1]),
        es_design=design.describe(), es_scheme=kw["scheme"],
        gradient_scale_at_B0=scale, kappa=float(design.averaged_gain()[0]),
        gain_adaptation=r.gain_adaptation, simulation=r.outcome)
    it = np.arange(len(r.history_E))
    reports = {"nominal": cost.report(), "ES optimum": cost.report(B)}
    figures = {
        "B": plot_B_history(it, r.history_B_hat, (lo, hi), "ES: B_n estimates (Fig. 2.8)"),
        "energy": plot_energy_history(it, {"E(l) (probe)": r.history_E,
                                           f"running mean ({window} it.)": r.history_mean},
                                      "ES: energy (Fig. 2.10)"),
        "paths": plot_paths(reports),
        "torques": plot_torques(reports),
    }
    return result, figures


def _optimize_ga(args, cost, _):
    from armlab.optimization.ga import run_ga

    return run_ga(cost, args)


def _optimize_nlp(args, cost, _):
    from armlab.optimization.nlp import run_nlp

    return run_nlp(cost, args)


def run_sensitivity(args) -> int:
    from armlab.errors import ArmlabInputError
    from armlab.optimization.sensitivity import DEFAULT_C_RANGE, METHODS, problem, \
        run_sensitivity as sensitivity

    if args.method not in METHODS:
        raise ArmlabInputError(f"unknown method {args.method!r}: choose sobol or morris")
    c_range = DEFAULT_C_RANGE if args.c_range is None else tuple(args.c_range)
    if len(c_range) != 2:
        raise ArmlabInputError(f"--c-range must be LO,HI, got {args.c_range!r}")
    problem(c_range)
    cost = make_cost(args)
    bar = _progress(None, f"sensitivity ({args.method})")
    last = [0]

    def progress(k):
        bar.update(k - last[0])
        last[0] = k

    r = sensitivity(cost, args.method, args.samples, args.seed, c_range, progress)
    bar.close()
    r["spring"] = cost.options.spring is not None
    r["model_options"] = cost.options.describe()
    idx = r["indices"]
    if args.out is not None:
        from armlab.optimization.figures import plot_sensitivity

        if args.method == "sobol":
            fig = plot_sensitivity(r["names"], idx["S1"], idx["S1_conf"], idx["ST"],
                                   idx["ST_conf"], "Sobol indices of E (Figs. 2.5-2.6)")
        else:
            fig = plot_sensitivity(r["names"], idx["mu_star"], idx["mu_star_conf"],
                                   title="Morris mu* of E, J (Figs. 2.5-2.6)",
                                   labels=("mu*", ""))
        _write(args.out, f"sensitivity_{args.method}", r, {"indices": fig})
    key = r["ranking_by"]
    lines = [f"{args.method}: {r['evaluations']} evaluations, {r['wall_s']:.1f} s; "
             f"{key} (95 % CI):"]
    conf = idx.get(f"{key}_conf", [0.0] * 14)
    for name, v, c in zip(r["names"], idx[key], conf):
        lines.append(f"  {name:<5} {v:9.4f} +- {c:.4f}")
    lines.append(f"B dominates C: {r['B_dominates_C']} (sum {key}: B {r['sum_B']:.4f}, "
                 f"C {r['sum_C']:.4f}; every joint: {r['B_dominates_C_every_joint']})")
    emit(args, r, "\n".join(lines))
    return 0


def run_time_energy(args) -> int:
    from armlab.optimization.results import SEED_FIGURES
    from armlab.optimization.time_energy import TimeEnergy, optimize_time_energy

    models = ("fit", "settle") if args.tf_model == "both" else (args.tf_model,)
    cost = make_cost(args)
    for m in models:
        TimeEnergy(cost, args.gamma, m, args.tolerance_deg)  # checks gamma up front
    start = time.perf_counter()
    from armlab.optimization.nlp import solve_nlp

    energy_opt = solve_nlp(cost, seed=0, starts=4)
    out = {"gamma": args.gamma, "spring": cost.options.spring is not None,
           "energy_optimum": {"B": energy_opt["B"].tolist(),
                              "energy_J": cost.energy(energy_opt["B"]), "t_f_s": cost.N * cost.dt},
           "models": {}, "seed_figures": SEED_FIGURES["time_energy"]}
    figures = {}
    for m in models:
        bar = _progress(None, f"time-energy ({m})")
        r = optimize_time_energy(cost, args.gamma, m, args.tolerance_deg,
                                 progress=lambda it: bar.update(it - bar.n))
        bar.close()
        hist_B = r.pop("es_history_B_hat")
        hist_c = r.pop("es_history_cost")
        hist_m = r.pop("es_history_mean")
        out["models"][m] = r
        if args.out is not None:
            from armlab.optimization.figures import plot_B_history, plot_energy_history, \
                plot_paths

            it = np.arange(len(hist_c))
            figures[f"{m}_B"] = plot_B_history(it, hist_B, None,
                                               f"Time-energy ES ({m} t_f): B_n (Fig. 2.14)")
            figures[f"{m}_cost"] = plot_energy_history(
                it, {"TE(l)": hist_c, "running mean": hist_m},
                f"Time-energy ES ({m} t_f): cost (2.63) (Fig. 2.16)", ylabel="TE")
            reports = {"nominal": cost.report(),
                       "energy optimum": cost.report(energy_opt["B"]),
                       f"time-energy ({m})": cost.report(np.asarray(r["nlp"]["B"]),
                                                         bounded=False)}
            figures[f"{m}_paths"] = plot_paths(reports, f"Time-energy paths ({m} t_f), Fig. 2.15")
    out["wall_s"] = time.perf_counter() - start
    if args.out is not None:
        _write(args.out, "time_energy", out, figures)
    lines = [f"time-energy (2.63), gamma = {args.gamma}; seed: TE 76.81 -> 65.97, t_f 8 -> "
             "4.909 s, E 41.43 J",
             f"  energy optimum: E = {out['energy_optimum']['energy_J']:.4f} J at t_f = 8 s"]
    for m, r in out["models"].items():
        n = r["nominal"]
        lines.append(f"  t_f model {m}: nominal TE {n['time_energy']:.3f} (E {n['energy_J']:.3f}"
                     f" J, t_f {n['t_f_s']:.3f} s)")
        for key in ("es", "nlp", "nlp_from_es"):
            x = r[key]
            lines.append(f"    {x['label']:<13} TE {x['time_energy']:.3f} "
                         f"({x['saving_pct_TE']:.2f} %), E {x['energy_J']:.3f} J, "
                         f"t_f {x['t_f_s']:.3f} s")
        lines.append(f"    ES: {r['es_iterations']} iterations ({r['es_stopped_by']}), "
                     f"{r['es_evaluations']} evaluations, {r['es_wall_s']:.2f} s")
    emit(args, out, "\n".join(lines))
    return 0
