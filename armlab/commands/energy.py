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
    o.add_argument("--starts", type=positive_int, default=None,
                   help="NLP starts (default 8: nominal + 7 seeded random)")
    o.add_argument("--solver", default="snopt", choices=("snopt", "ipopt"),
                   help="NLP solver (default snopt)")
    o.add_argument("--limits", action="store_true",
                   help="NLP: add the URDF effort and velocity limits as constraints")
    o.add_argument("--es-gain", type=positive_float, default=None, metavar="EPS_K",
                   help="ES gain epsilon*K (default: the documented design)")
    o.add_argument("--es-amplitude", type=positive_float, default=None, metavar="A",
                   help="ES dither amplitude, normalized units (default 8)")
    o.add_argument("--es-h", type=float, default=None, metavar="H",
                   help="ES washout pole, 0 < h < 1 (default 0.5)")
    o.add_argument("--es-phases", type=float_list, default=None, metavar="P1,...,P7",
                   help="ES demodulation phases, rad (default: -arg W(e^jw))")
    o.add_argument("--es-max-iterations", type=positive_int, default=None,
                   help="ES iteration cap (default 4000)")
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


def run_optimize(args) -> int:
    from armlab.errors import ArmlabInputError

    raise ArmlabInputError(f"unknown method {args.method!r}")


def run_sensitivity(args) -> int:
    from armlab.errors import ArmlabInputError

    raise ArmlabInputError(f"unknown method {args.method!r}")


def run_time_energy(args) -> int:
    from armlab.errors import ArmlabInputError

    raise ArmlabInputError("time-energy is not built yet")
