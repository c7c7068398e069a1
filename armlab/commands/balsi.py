"""``armlab balsi``: the Chapter 4 experiments (BaLSI, no identifier, Slotine-Li).

``armlab balsi run --case regulation|tracking [--identifier balsi|none|slotine-li|all]``
simulates one case (all three identifiers with ``all``), writes
``balsi_<case>_<identifier>.json``, the trajectories (``.npz``) and the figures under
``--out``, and prints the summary. ``armlab balsi seed-regressor`` tests whether the
seed's parametrization (4.47)-(4.50) is exact. ``armlab balsi region --points N --seed S``
runs the 7-DOF BaLSI at seeded random points of link-mass errors and payloads and
prints the table.
"""

from __future__ import annotations

from armlab.commands.options import (
    add_chain_options,
    add_html_option,
    add_json_flag,
    add_out_option,
    add_value_options,
    check_html,
    emit,
    float_list,
    nonnegative_int,
    positive_float,
    positive_int,
    replay_record,
)

# Kept here (not imported) so that building the parser does not import Drake;
# tests/commands/test_balsi_cli.py checks them against the library's.
CASES = ("regulation", "tracking")
ARM_CASES = ("pick-place", "energy-optimal")
LAWS = ("auto", "relaxed", "exact")
IDENTIFIER_CHOICES = ("balsi", "none", "slotine-li", "exact", "all")


#: ``balsi run``'s options of the 7-DOF arm, each None unless given (the case's default):
#: flag, type, metavar, help (see add_value_options)
_RUN_BAXTER = (
    ("--payload", float, "KG", "baxter: unknown payload at the chain's end, kg (default 1 on "
                               "Baxter; on another arm the same fraction of the arm's mass)"),
    ("--payload-com", float_list, "X,Y,Z",
     "baxter: the payload's centre of mass in the gripper frame, m"),
    ("--model-error", float, "F",
     "baxter: relative error of the model's link masses (default 0.3)"),
)

#: ``balsi run``'s timing, Lyapunov, estimate and gain options, likewise
_RUN_TUNING = (
    ("--duration", positive_float, "S", "simulated seconds (default 20)"),
    ("--T", float, "S", "maximum time between events, T of (4.8) (default 5)",
     {"dest": "period"}),
    ("--V", float_list, "W1,W2", "V = (W1|e1|^2 + W2|e2|^2)/2, or 16 entries of P in "
                                 "E^T P E / 2 (default: the seed's for the case)"),
    ("--a", float_list, "C1,C2", "a = C1|e1|^2 + C2|e2|^2, or 16 entries of P in E^T P E"),
    ("--theta0", float_list, "A1,A2,A3,A4",
     "initial estimate of [a1, a2, a3, a4] (default: the seed's, mapped)"),
    ("--theta0-seed", float_list, "T1,T2,T3,T4",
     "initial estimate in the seed's coordinates [a1, a2, a3^2-a4^2, a3 a4]"),
    ("--theta-lower", float_list, "L1,...,L4", "lower corner of the box Theta"),
    ("--theta-upper", float_list, "U1,...,U4", "upper corner of the box Theta"),
    ("--law", None, None, "auto: (4.20) when feasible, else (4.22) (default); relaxed: "
                          "(4.22); exact: (4.20)", {"choices": LAWS}),
    ("--gamma", float, None, "weight gamma of (4.22) (default 1e6)"),
    ("--alpha", float, None, "backstepping gain alpha (times I; default 1)"),
    ("--beta", float, None, "backstepping gain beta (times I; default 1)"),
)


def register(sub) -> None:
    p = sub.add_parser("balsi", help="BaLSI adaptive control of the two-link arm (Chapter 4)")
    bsub = p.add_subparsers(dest="balsi_command", metavar="SUBCOMMAND", parser_class=type(p))
    bsub.required = True
    r = bsub.add_parser("run", help="simulate a case of Sec. 4.3-4.4, or on the 7-DOF arm")
    r.add_argument("--arm", default=None, choices=("two-link", "baxter"),
                   help="the seed's two-link arm or the 7-DOF Baxter (any --urdf arm); "
                        "default: two-link for regulation and tracking, the 7-DOF path "
                        "for pick-place and energy-optimal")
    r.add_argument("--case", required=True, choices=CASES + ARM_CASES,
                   help="two-link: regulation (Sec. 4.3) or tracking (Sec. 4.4); baxter: "
                        "pick-place or energy-optimal")
    r.add_argument("--identifier", default="balsi", choices=IDENTIFIER_CHOICES,
                   help="balsi (default), none (theta_hat = theta_hat_0), slotine-li, exact "
                        "(baxter: the true model), or all")
    add_value_options(r, _RUN_BAXTER)
    add_chain_options(r, scope="baxter (the payload hangs from the chain's end): ")
    add_value_options(r, _RUN_TUNING)
    r.add_argument("--no-figures", action="store_true", help="write only the JSON and NPZ files")
    r.add_argument("--ok-bound", type=positive_float, default=0.1, metavar="RAD",
                   help="max joint-angle error over the last 2 s above which a run that "
                        "completes is 'poor', not 'ok' (default 0.1 rad: 10 cm at a 1 m "
                        "reach)")
    add_out_option(r)
    add_html_option(r)
    add_json_flag(r)
    r.set_defaults(run=run_balsi)
    g = bsub.add_parser("region", help="7-DOF BaLSI at seeded random points of link-mass "
                                       "errors, payloads and centres of mass")
    g.add_argument("--points", type=positive_int, default=30,
                   help="random points, each run on every path (default 30)")
    g.add_argument("--seed", type=nonnegative_int, default=0, help="random seed (default 0)")
    g.add_argument("--case", choices=ARM_CASES, action="append", default=None,
                   help="a path (repeatable; default both)")
    g.add_argument("--no-named", action="store_true",
                   help="only the random points (not the named ones in front)")
    add_json_flag(g)
    g.set_defaults(run=run_region)
    s = bsub.add_parser("seed-regressor", help="is the seed's (4.49) parametrization exact?")
    s.add_argument("--samples", type=positive_int, default=500, help="random states (default 500)")
    s.add_argument("--seed", type=nonnegative_int, default=0, help="random seed (default 0)")
    add_json_flag(s)
    s.set_defaults(run=run_seed_regressor)


def config_from_args(args):
    from armlab.experiments.balsi import BalsiConfig

    idents = ("balsi", "none", "slotine-li") if args.identifier == "all" else (args.identifier,)
    tup = (lambda v: None if v is None else tuple(v))
    return BalsiConfig(args.case, idents, args.duration, args.period, tup(args.V), tup(args.a),
                       tup(args.theta0), tup(args.theta0_seed), tup(args.theta_lower),
                       tup(args.theta_upper), args.law, args.gamma, args.alpha, args.beta)


def _num(x) -> str:
    return "n/a" if x is None else f"{x:.3g}"


def _text(s: dict) -> str:
    theta = ", ".join(f"{x:.6g}" for x in s["theta_hat_final"])
    settle = "never" if s["settle_time_s"] is None else f"{s['settle_time_s']:.3g} s"
    trig = ", ".join(f"{t:.4g} ({r})" for t, r in zip(s["trigger_times_s"], s["trigger_reasons"]))
    lines = [
        f"{s['case']} / {s['identifier']}: {s['status']} at t = {s['t_end_s']:.4g} s"
        + (f" ({s['divergence_reason']})" if s["divergence_reason"] else "")
        + (f" ({s['status_reason']})" if s.get("status_reason") else ""),
        f"  max angle error: last 2 s {_num(s['tracking_error_last_2s_rad'])} rad, whole run "
        f"{_num(s['max_abs_angle_error_rad'])} rad",
        f"  events: {trig or 'none'}   switches: {s['switches']} (p = {s['p']})",
        f"  theta_hat final: [{theta}]   true: {s['theta_true']}",
        f"  final |E|: {s['final_error_norm']:.3g}   settle (|E| < {s['settle_tol']:g}): "
        f"{settle}   torque peaks: {[round(x, 2) for x in s['torque_peak_nm']]} N m",
        f"  wall: {s['wall_s']:.3f} s ({s['realtime_factor']:.1f}x real time)",
    ]
    return "\n".join(lines)


def _judge(result, bound: float) -> None:
    """Each run's status against ``--ok-bound`` (before anything is written)."""
    from armlab.scoring.balsi import rejudge

    for run in result.runs.values():
        run.summary = rejudge(run.summary, bound)


def _run_baxter(args) -> int:
    from armlab.errors import ArmlabInputError
    from armlab.experiments.balsi_arm import BalsiArmConfig, run_balsi_arm

    if args.case not in ARM_CASES:
        raise ArmlabInputError(f"--case {args.case!r} is a two-link case; the 7-DOF arm "
                               f"takes {' or '.join(ARM_CASES)}")
    two_link_only = [f for f in ("duration", "period", "V", "a", "theta0", "theta0_seed",
                                 "theta_lower", "theta_upper", "law", "gamma", "alpha",
                                 "beta", "html") if getattr(args, f) is not None]
    if two_link_only:
        raise ArmlabInputError(f"--{two_link_only[0].replace('_', '-')} applies to the "
                               "two-link arm only")
    idents = ("balsi", "none", "slotine-li", "exact") if args.identifier == "all" \
        else (args.identifier,)
    options = None
    if args.urdf is not None or args.base is not None or args.tip is not None:
        from armlab.models.options import ModelOptions

        options = ModelOptions(urdf=args.urdf, base=args.base, tip=args.tip)
    r = run_balsi_arm(BalsiArmConfig(args.case, idents, args.payload,
                                     None if args.payload_com is None
                                     else tuple(args.payload_com), args.model_error,
                                     options=options))
    _judge(r, args.ok_bound)
    r.write(args.out)
    result = r.to_json()
    runs = result["runs"].values() if "runs" in result else [result]
    text = "\n".join(
        f"{s['arm']} {s['case']} / {s['identifier']}: {s['status']}; events "
        f"{[round(t, 3) for t in s['trigger_times_s']]}; torque prediction rms "
        f"{s['torque_prediction_rms_Nm']:.3g} N m, {100 * s['torque_prediction_rel']:.3g} % "
        f"of the identified {s['identified_torque_rms_Nm']:.3g} N m; "
        f"tracking, last 2 s: {s['tracking_error_last_2s_rad']} rad (whole run "
        f"{s['max_abs_angle_error_rad']} rad)" for s in runs)
    emit(args, result, text)
    return 0


def run_balsi(args) -> int:
    from armlab.errors import ArmlabInputError
    from armlab.experiments.balsi import run_balsi as balsi

    # the case names the arm: an arm case (pick-place, energy-optimal) runs on the
    # 7-DOF path (Baxter, or the --urdf arm) without --arm baxter
    arm = args.arm or ("baxter" if args.case in ARM_CASES else "two-link")
    if arm == "baxter":
        return _run_baxter(args)
    if args.case not in CASES or args.identifier == "exact":
        bad = args.case if args.case not in CASES else "--identifier exact"
        raise ArmlabInputError(f"{bad!r} applies to --arm baxter only")
    for flag in ("payload", "payload_com", "model_error", "urdf", "base", "tip"):
        if getattr(args, flag) is not None:
            raise ArmlabInputError(
                f"--{flag.replace('_', '-')} applies to the arm cases "
                f"({' and '.join(ARM_CASES)}), not the two-link {args.case!r}")

    config = config_from_args(args)
    html = check_html(args)
    r = balsi(config)
    _judge(r, args.ok_bound)
    r.write(args.out, figures=not args.no_figures)
    result = r.to_json()
    if html is not None:
        result["replay"] = replay_record(r.write_replay(html))
    if len(r.runs) == 1:
        text = _text(result)
    else:
        text = "\n".join(_text(s) for s in result["runs"].values())
    emit(args, result, text)
    return 0


def run_region(args) -> int:
    import sys

    from armlab.experiments.balsi_region import region_table
    from armlab.experiments.balsi_region import run_region as region

    def progress(r):
        print(f"{r['case']} {r['model_error']:+.3f} {r['payload_kg']:.2f} kg: {r['status']}",
              file=sys.stderr, flush=True)

    result = region(args.points, args.seed, tuple(args.case or ARM_CASES), not args.no_named,
                    progress=progress)
    emit(args, result, region_table(result))
    return 0


def run_seed_regressor(args) -> int:
    from armlab.diagrams.balsi_cases import SEED_THETA0, lumped_from_seed
    from armlab.models.two_link import lumped_parameters, make_two_link_plant
    from armlab.verification.seed_regressor import residuals

    lumped = lumped_parameters(make_two_link_plant())
    guess = lumped_from_seed(SEED_THETA0)
    r = residuals(lumped.theta, lumped.gravity, samples=args.samples, seed=args.seed,
                  a_inside=guess)
    exact = r["with_gravity"] <= 1e-9 * max(r["scale"], 1.0)
    result = {
        "exact": bool(exact),
        "max_residual_with_gravity_rad_s2": r["with_gravity"],
        "max_residual_without_gravity_rad_s2": r["without_gravity"],
        "max_residual_without_gravity_den_at_guess_rad_s2": r["without_gravity_den_at_other"],
        "max_abs_qdd_rad_s2": r["scale"],
        "samples": args.samples,
        "seed": args.seed,
        "verdict": "not exact: (4.48)-(4.49) omit gravity (-M^-1 G); without gravity they are "
                   "an identity only with den, a5, a6 at the true parameters, i.e. not linear "
                   "in theta",
    }
    text = "\n".join([
        f"seed's (4.47)-(4.50) exact: {result['exact']}",
        f"  max |f + g theta - (qdd - qdd_des)|, gravity on:  {r['with_gravity']:.4g} rad/s^2",
        f"  same, gravity off, den at true theta:         {r['without_gravity']:.3g} rad/s^2",
        "  same, gravity off, den at theta_hat_0:         "
        f"{r['without_gravity_den_at_other']:.4g} rad/s^2",
        f"  (largest |qdd| seen: {r['scale']:.4g} rad/s^2, {args.samples} states)",
        f"  {result['verdict']}",
    ])
    emit(args, result, text)
    return 0
