"""``armlab energy``: energy-optimal S-curve motions (seed Sec. 2.3-2.6).

Parse, call :mod:`armlab.experiments` (energy_nominal, energy_optimize,
energy_sensitivity, energy_time), write, emit.
"""

from __future__ import annotations

import numpy as np

from armlab.commands.energy_common import (
    add_energy_options,
    add_plant_options,
    es_settings_of,
    optimized,
    progress,
    setup_of,
)
from armlab.commands.energy_on_plant import run_compare_on_plant, run_optimize_on_plant
from armlab.commands.options import (
    add_html_option,
    add_json_flag,
    add_value_options,
    emit,
    float_list,
    nonnegative_int,
    nonnegative_float,
    positive_float,
    positive_int,
)

METHODS = ("es", "ga", "ga-islands", "nlp")  # the experiment layer's; checked by a test
ES_SCHEMES = ("averaged", "plain", "newton")


#: ``energy optimize``'s GA and NLP sizes, each None unless given (the method's default):
#: flag, type, metavar, help (see add_value_options)
_GA_NLP = (
    ("--generations", positive_int, None, "GA generations (default 400, the seed's)"),
    ("--population", positive_int, None, "GA population (default 200, the seed's)"),
    ("--tol-fun", nonnegative_float, "TOL",
     "GA stall tolerance (default 1e-6, the seed's TolFun; 0 runs every generation)"),
    ("--starts", positive_int, None, "NLP starts (default 8: nominal + 7 seeded random)"),
)

#: ``energy optimize``'s ES tuning, likewise (None: the scheme's design rule)
_ES_TUNING = (
    ("--es-gain", positive_float, "KAPPA",
     "ES averaged gain kappa, eps K = kappa/|W| (default: the design rule of the scheme)"),
    ("--es-amplitude", positive_float, "A", "ES dither amplitude in the scheme's coordinates "
                                            "(default 0.05 in ln B for averaged, 10 in B_n "
                                            "for plain)"),
    ("--es-sigma", positive_float, "SIGMA", "ES time-scale separation: at most SIGMA dither "
                                            "amplitudes of motion per iteration (default 0.35)"),
    ("--es-h", float, "H", "ES washout pole, 0 < h < 1 (default 0.5)"),
    ("--es-phases", float_list, "P1,...,P7", "ES demodulation phases, rad (default: -arg "
                                             "W(e^jw))"),
    ("--es-max-iterations", positive_int, None, "ES iteration cap (default 8000)"),
)


def _subcommand(esub, name: str, text: str):
    """A subcommand of ``armlab energy`` with the flags every one takes."""
    p = esub.add_parser(name, help=text)
    add_energy_options(p)
    return p


def _outputs(p, writes: str, run) -> None:
    """The folder a subcommand writes (``writes`` says what), ``--json`` and its runner."""
    p.add_argument("--out", default=None, metavar="DIR", help=writes)
    add_json_flag(p)
    p.set_defaults(run=run)


def register(sub) -> None:
    p = sub.add_parser("energy", help="energy-optimal S-curve trajectories (Chapter 2)")
    esub = p.add_subparsers(dest="energy_command", metavar="SUBCOMMAND", parser_class=type(p))
    esub.required = True

    _register_nominal(esub)
    _register_optimize(esub)
    _register_compare_on_plant(esub)
    _register_sensitivity(esub)
    _register_time_energy(esub)


def _register_nominal(esub) -> None:
    n = _subcommand(esub, "nominal", "energy, per-joint breakdown and limits of a motion")
    n.add_argument("--B", type=float_list, default=None, metavar="B1,...,B7",
                   help="rates B_i (default Table 2.6); must lie within (2.15)-(2.16)")
    _outputs(n, "also write nominal.json and torques.png into DIR", run_nominal)


def _register_optimize(esub) -> None:
    o = _subcommand(esub, "optimize", "minimize E(B) by ES, GA, GA islands or NLP")
    o.add_argument("--method", required=True, metavar="METHOD",
                   help="es | ga | ga-islands | nlp")
    o.add_argument("--seed", type=nonnegative_int, default=0, help="random seed (default 0)")
    o.add_argument("--workers", type=positive_int, default=1,
                   help="processes evaluating the GA population (default 1)")
    add_value_options(o, _GA_NLP)
    o.add_argument("--solver", default="snopt", choices=("snopt", "ipopt"),
                   help="NLP solver (default snopt)")
    o.add_argument("--limits", action="store_true",
                   help="NLP: add the URDF effort and velocity limits as constraints")
    o.add_argument("--es-scheme", default="averaged", choices=ES_SCHEMES,
                   help="ES scheme: averaged (period-averaged gradient, rate limit, adapted "
                        "gain, u = ln B; the default), plain (Fig. 2.7 as printed, fixed "
                        "gain, normalized B; the first implementation) or newton (averaged, "
                        "each gradient component divided by its online curvature estimate)")
    add_value_options(o, _ES_TUNING)
    add_html_option(o)
    o.add_argument("--on-plant", action="store_true",
                   help="minimize the energy measured on the realistic plant (executed "
                        "motions; methods es | ga | nlp, nlp = SNOPT on the model, executed)")
    add_plant_options(o)
    _outputs(o, "write optimize_<method>.json and the figures into DIR", run_optimize)


def _register_compare_on_plant(esub) -> None:
    c = _subcommand(esub, "compare-on-plant",
                    "nominal, model optimum, ES on the plant, the plant's optimum and the "
                    "fitted-friction optimum, all executed on one plant")
    add_plant_options(c)
    c.add_argument("--seed", type=nonnegative_int, default=0,
                   help="seed of the NLP starts, the fit's motions and the noise (default 0)")
    c.add_argument("--starts", type=positive_int, default=8,
                   help="NLP starts of each SNOPT solve (default 8)")
    c.add_argument("--noise-seeds", type=positive_int, default=None, metavar="N",
                   help="with --noise: run the ES row for noise seeds 0..N-1 (model and "
                        "plant optima once, noise-free) and print the distribution of its "
                        "gap to the plant's optimum")
    c.add_argument("--workers", type=positive_int, default=1,
                   help="processes running the noise seeds (default 1; same result)")
    _outputs(c, "write compare_on_plant.json (compare_on_plant_noise_seeds.json with "
                "--noise-seeds) into DIR", run_compare_on_plant)


def _register_sensitivity(esub) -> None:
    s = _subcommand(esub, "sensitivity", "Sobol or Morris sensitivity of E over B_i, C_i")
    s.add_argument("--method", default="sobol", metavar="METHOD", help="sobol | morris")
    s.add_argument("--samples", type=positive_int, default=None,
                   help="base samples (Sobol, default 256) or trajectories (Morris, default 64)")
    s.add_argument("--seed", type=nonnegative_int, default=0, help="random seed (default 0)")
    s.add_argument("--c-range", type=float_list, default=None, metavar="LO,HI",
                   help="bounds of every C_i (default 2.5,3.5)")
    _outputs(s, "write sensitivity_<method>.json and .png into DIR", run_sensitivity)


def _register_time_energy(esub) -> None:
    t = _subcommand(esub, "time-energy", "time-energy optimization (2.63)-(2.64)")
    t.add_argument("--gamma", type=nonnegative_float, default=5.0,
                   help="weight of t_f in (2.63), J/s (default 5)")
    t.add_argument("--tf-model", default="both", choices=("fit", "settle", "both"),
                   help="t_f from the seed's fit (2.64), from the trajectory's settling "
                        "time, or both (default)")
    t.add_argument("--tolerance-deg", type=positive_float, default=0.5,
                   help="settling tolerance of every joint, deg (default 0.5)")
    _outputs(t, "write time_energy.json and figures into DIR", run_time_energy)

def run_nominal(args) -> int:
    import time

    from armlab.experiments.energy_nominal import NominalConfig
    from armlab.experiments.energy_nominal import run_nominal as nominal

    start = time.perf_counter()
    r = nominal(NominalConfig(setup_of(args), None if args.B is None else tuple(args.B)))
    if args.out is not None:
        r.write(args.out)
    result = r.to_json()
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


def run_optimize(args) -> int:
    if args.on_plant:
        return run_optimize_on_plant(args)
    if (args.friction is not None or args.payload != 0.0 or args.noise != 0.0
            or args.no_plant_damping or args.no_saturation or args.tracking_rate is not None):
        from armlab.errors import ArmlabInputError

        raise ArmlabInputError("--friction, --payload, --noise and the other plant options "
                               "need --on-plant")
    from armlab.experiments.energy_optimize import (
        OptimizeConfig,
        run_optimize,
    )

    es = es_settings_of(args)
    config = OptimizeConfig(args.method, setup_of(args), args.seed, args.workers,
                            args.generations, args.population, args.tol_fun, args.starts,
                            args.solver, args.limits, es)
    result = optimized(args, run_optimize, config, args.method)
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


def run_sensitivity(args) -> int:
    from armlab.experiments.energy_sensitivity import (
        SensitivityConfig,
        run_energy_sensitivity,
    )
    from armlab.optimization.sensitivity import DEFAULT_C_RANGE

    c_range = DEFAULT_C_RANGE if args.c_range is None else tuple(args.c_range)
    config = SensitivityConfig(args.method, args.samples, args.seed, c_range, setup_of(args))
    result = optimized(args, run_energy_sensitivity, config, f"sensitivity ({args.method})")
    idx, key = result["indices"], result["ranking_by"]
    lines = [f"{args.method}: {result['evaluations']} evaluations, {result['wall_s']:.1f} s; "
             f"{key} (95 % CI):"]
    conf = idx.get(f"{key}_conf", [0.0] * 14)
    for name, v, c in zip(result["names"], idx[key], conf):
        lines.append(f"  {name:<5} {v:9.4f} +- {c:.4f}")
    lines.append(f"B dominates C: {result['B_dominates_C']} (sum {key}: B "
                 f"{result['sum_B']:.4f}, C {result['sum_C']:.4f}; every joint: "
                 f"{result['B_dominates_C_every_joint']})")
    emit(args, result, "\n".join(lines))
    return 0


def run_time_energy(args) -> int:
    from armlab.experiments.energy_time import TimeEnergyConfig
    from armlab.experiments.energy_time import run_time_energy as time_energy

    models = ("fit", "settle") if args.tf_model == "both" else (args.tf_model,)
    config = TimeEnergyConfig(args.gamma, models, args.tolerance_deg, setup_of(args))
    bars = {}

    def report(model, it):
        if model not in bars:
            bars[model] = progress(None, f"time-energy ({model})")
        bars[model][1](it)

    r = time_energy(config, report)
    for bar, _ in bars.values():
        bar.close()
    if args.out is not None:
        r.write(args.out)
    out = r.to_json()
    lines = [f"time-energy (2.63), gamma = {args.gamma}; seed: TE 76.81 -> 65.97, t_f 8 -> "
             "4.909 s, E 41.43 J",
             f"  energy optimum: E = {out['energy_optimum']['energy_J']:.4f} J at t_f = 8 s"]
    for m, res in out["models"].items():
        n = res["nominal"]
        lines.append(f"  t_f model {m}: nominal TE {n['time_energy']:.3f} (E {n['energy_J']:.3f}"
                     f" J, t_f {n['t_f_s']:.3f} s)")
        for key in ("es", "nlp", "nlp_from_es"):
            x = res[key]
            lines.append(f"    {x['label']:<13} TE {x['time_energy']:.3f} "
                         f"({x['saving_pct_TE']:.2f} %), E {x['energy_J']:.3f} J, "
                         f"t_f {x['t_f_s']:.3f} s")
        lines.append(f"    ES: {res['es_iterations']} iterations ({res['es_stopped_by']}), "
                     f"{res['es_evaluations']} evaluations, {res['es_wall_s']:.2f} s")
    emit(args, out, "\n".join(lines))
    return 0
