"""``armlab model``: the arm model, its verification, and its terms at a state.

Parse, call :mod:`armlab.experiments.model`, emit.
"""

from __future__ import annotations

import numpy as np

from armlab.commands.options import (
    add_json_flag,
    add_model_options,
    emit,
    float_list,
    model_options_from,
    nonnegative_int,
    positive_int,
)


def register(sub) -> None:
    p = sub.add_parser("model", help="the arm model: joints, limits, masses, spring")
    add_model_options(p, arms=("right", "left", "both"))
    add_json_flag(p)
    p.set_defaults(run=run_describe)
    msub = p.add_subparsers(dest="model_command", metavar="SUBCOMMAND",
                            parser_class=type(p))
    v = msub.add_parser("verify", help="three-way dynamics check, DH check, seed tables")
    add_model_options(v)
    v.add_argument("--samples", type=positive_int, default=200,
                   help="random states for the dynamics check (default 200)")
    v.add_argument("--seed", type=nonnegative_int, default=0, help="random seed (default 0)")
    v.add_argument("--out", default=None, metavar="DIR",
                   help="also write verify.json into DIR")
    add_json_flag(v)
    v.set_defaults(run=run_verify)
    t = msub.add_parser("terms", help="M, C, G and inverse dynamics at one state")
    add_model_options(t)
    t.add_argument("--q", type=float_list, required=True, metavar="Q1,...,Qn",
                   help="joint angles, rad")
    t.add_argument("--v", type=float_list, default=None, metavar="V1,...,Vn",
                   help="joint velocities, rad/s (default 0)")
    add_json_flag(t)
    t.set_defaults(run=run_terms)
    g = msub.add_parser("regressor", help="the URDF's regressor and base parameters, checked")
    add_model_options(g)
    g.add_argument("--samples", type=positive_int, default=200,
                   help="random states of the check (default 200)")
    g.add_argument("--seed", type=nonnegative_int, default=1, help="random seed (default 1)")
    g.add_argument("--friction", default="", metavar="KINDS",
                   help="also identify friction: viscous, coulomb or viscous,coulomb")
    add_json_flag(g)
    g.set_defaults(run=run_regressor)


def run_describe(args) -> int:
    from armlab.experiments.model import ModelConfig, describe_model

    info = describe_model(ModelConfig(args.arm, model_options_from(args))).to_json()
    title = (f"Baxter {info['arm']} arm" if info["chain"]["baxter"] else
             f"{info['arm']} ({info['chain']['urdf']}, {info['chain']['base']} -> "
             f"{info['chain']['tip'][0]})")
    lines = [f"{title}: {len(info['joints'])} joints, {info['num_actuators']} actuators, "
             f"moving mass {info['total_mass_kg']:.5f} kg"]

    def bound(x):
        return "unbounded" if x is None else f"{x:+.5f}"

    def limit(x, unit):
        return "unlimited" if x is None else f"<= {x} {unit}"

    for j in info["joints"]:
        lines.append(f"  {j['name']:<10} [{bound(j['lower_rad'])}, {bound(j['upper_rad'])}] "
                     f"rad  |v| {limit(j['velocity_limit_rad_s'], 'rad/s')}  |tau| "
                     f"{limit(j['effort_limit_nm'], 'N m')}  damping {j['damping_nms_rad']}")
    baxter = (f"hand mass {'on' if info['hand'] else 'off'}, " if "hand" in info else "")
    spring = (f", S1 spring {'on' if info['spring'] else 'off'}" if "spring" in info else "")
    lines.append(f"{baxter}damping {'on' if info['damping'] else 'off'}{spring}, "
                 f"g = {info['gravity_m_s2']} m/s^2")
    emit(args, info, "\n".join(lines))
    return 0


def run_verify(args) -> int:
    from armlab.experiments.model import AGREEMENT_TOLERANCE, VerifyConfig, verify_model

    r = verify_model(VerifyConfig(args.arm, model_options_from(args), args.samples,
                                  args.seed))
    if args.out is not None:
        r.write(args.out)
    result = r.to_json()
    lines = [
        f"dynamics over {result['samples']} random states ({result['chain']['label']}):",
        f"  Drake vs Euler-Lagrange   max rel err {result['max_rel_err_drake_vs_lagrange']:.2e}",
        f"  Drake vs Pinocchio        max rel err {result['max_rel_err_drake_vs_pinocchio']:.2e}",
        f"  Lagrange vs Pinocchio     max rel err {result['max_rel_err_lagrange_vs_pinocchio']:.2e}",
        f"  Mdot - 2C skew residual   {result['max_skew_residual']:.2e}",
        f"  min eig M                 {result['min_mass_matrix_eigenvalue']:.3e} kg m^2",
        f"  inverse(forward(tau))     {result['max_rel_err_inverse_forward_drake']:.2e} (Drake)",
    ]
    if result["seed_table_discrepancies"] is not None:
        lines += [
            f"DH (Table 2.1): joint offsets "
            f"{np.round(result['dh_joint_offsets_rad'], 6).tolist()} rad, max position error "
            f"{result['dh_max_position_err_m']:.2e} m",
            f"seed tables: {len(result['seed_table_discrepancies'])} discrepancies"
            " (--json lists them)"]
    else:
        lines.append(f"seed tables: {result['seed_checks']}")
    lines.append(f"verdict: {'PASS' if r.passed else 'FAIL'} (three-way agreement <= "
                 f"{AGREEMENT_TOLERANCE:g})")
    emit(args, result, "\n".join(lines))
    return 0 if r.passed else 1


def run_terms(args) -> int:
    from armlab.experiments.model import TermsConfig, model_terms

    r = model_terms(TermsConfig(tuple(args.q), None if args.v is None else tuple(args.v),
                                args.arm, model_options_from(args)))
    result = r.to_json()
    text = "\n".join(f"{k}: {np.array2string(np.asarray(x), precision=6)}"
                     for k, x in result.items())
    emit(args, result, text)
    return 0


def run_regressor(args) -> int:
    from armlab.errors import ArmlabInputError
    from armlab.experiments.model import RegressorConfig, regressor_report

    friction = tuple(k.strip() for k in args.friction.split(",") if k.strip())
    bad = [k for k in friction if k not in ("viscous", "coulomb")]
    if bad:
        raise ArmlabInputError(f"unknown friction kind {bad[0]!r}: viscous or coulomb")
    r = regressor_report(RegressorConfig(args.arm, model_options_from(args), args.samples,
                                         args.seed, friction)).to_json()
    text = "\n".join([
        f"regressor of {r['chain']['label']}: {r['parameters']} parameters, "
        f"{r['base_parameters']} base (identifiable) ones",
        f"  max |regressor x parameters - model| over {r['samples']} states: "
        f"{r['max_abs_residual']:.2e}",
        *(f"    {k:<22} {v:.2e}" for k, v in r["residuals"].items()),
        f"  wall {r['wall_s']:.2f} s"])
    emit(args, r, text)
    return 0
