"""``armlab arms``: the arm gallery (every serial arm of example-robot-data 6.0.0 that
armlab is checked on) through the model check, the regressor, the delay loop and
BaLSI, one row per arm.

Parse, call :mod:`armlab.experiments.arm_gallery`, emit.
"""

from __future__ import annotations

from armlab.commands.options import (
    add_json_flag,
    add_out_option,
    comma_names,
    emit,
    float_list,
    nonnegative_int,
    positive_int,
)


def register(sub) -> None:
    p = sub.add_parser("arms", help="the arm gallery: every example-robot-data arm through "
                                    "verify, regressor, delay loop and BaLSI")
    p.add_argument("--arm-names", type=comma_names, default=(), metavar="NAMES",
                   help="comma-separated gallery names (default: all; `armlab arms --list`)")
    p.add_argument("--generated", type=nonnegative_int, default=0, metavar="N",
                   help="also run generated arms random_0 .. random_<N-1> (random, "
                        "physically valid 5-7-DOF arms; default 0)")
    p.add_argument("--list", action="store_true", help="list the gallery and exit")
    p.add_argument("--checks", type=comma_names,
                   default=("verify", "regressor", "delay", "balsi"), metavar="CHECKS", help="verify,regressor,delay,balsi (default: all)")
    p.add_argument("--designs", type=comma_names, default=("robust",), metavar="DESIGNS",
                   help="delay-loop designs (default robust; seed,robust,impedance)")
    p.add_argument("--delays", type=float_list, default=[1.0], metavar="D,...",
                   help="input delays, s (default 1)")
    p.add_argument("--model-errors", type=float_list, default=[0.0, 0.1], metavar="E,...",
                   help="remote link-mass errors (default 0,0.1)")
    p.add_argument("--workers", type=positive_int, default=2,
                   help="processes (default 2)")
    add_out_option(p)
    add_json_flag(p)
    p.set_defaults(run=run)


def _fmt(v, spec=".3g"):
    return "-" if v is None else format(v, spec)


def _run_text(x) -> str:
    head = f"{x['design']} {x['delay_s']:g} {x['model_error']:+g}: "
    if x.get("status") == "diverged":
        return head + f"diverged at {x['t_end_s']:.2f} s"
    return (head + f"{x.get('status', 'refused')}, {_fmt(x.get('max_abs_error_rad'))} / "
            f"{_fmt(x.get('max_abs_error_since_arrival_rad'))}, "
            f"{_fmt(x.get('ratio_to_delay_free'), '.2f')}x")


def _text(rows) -> str:
    lines = ["| arm | base -> tip | DOF | verify | base params | delay-free tail | delay runs "
             "(design, D, E: status, tail max |e| / max |e| over [D, end], ratio to "
             "delay-free) | BaLSI |", "|" + " --- |" * 8]
    for r in rows:
        a = r["arm"]
        runs = r.get("delay", {}).get("runs", []) if isinstance(r.get("delay"), dict) else []
        delay = "; ".join(_run_text(x) for x in runs)
        free = r.get("delay", {}).get("delay_free", {}) if isinstance(r.get("delay"), dict) \
            else {}
        b = r.get("balsi", {})
        lines.append(f"| {a['name']} | {a['base'] or '(root)'} -> {a['tip'] or '(end)'} | "
                     f"{r.get('dof', '-')} | "
                     f"{_fmt(r.get('verify', {}).get('max_rel_err'))} | "
                     f"{r.get('regressor', {}).get('base_parameters', '-')} | "
                     f"{_fmt(free.get('max_abs_error_rad'))} | {delay or '-'} | "
                     f"{b.get('status', b.get('refused', '-'))} |")
    return "\n".join(lines)


def run(args) -> int:
    from armlab.experiments.arm_gallery import GalleryConfig, run_gallery
    from armlab.io import write_result_json
    from armlab.models.gallery import ARMS

    if args.list:
        emit(args, {"arms": [a.describe() for a in ARMS]},
             "\n".join(f"{a.name}: {a.robot}, {a.urdf} ({a.base} -> {a.tip})" for a in ARMS))
        return 0
    config = GalleryConfig(arms=args.arm_names, checks=args.checks, designs=args.designs,
                           delays=tuple(args.delays), model_errors=tuple(args.model_errors),
                           workers=args.workers, generated=args.generated)
    result = run_gallery(config).to_json()
    from pathlib import Path

    write_result_json(Path(args.out) / "arms.json", result)
    emit(args, result, _text(result["rows"]))
    return 0
