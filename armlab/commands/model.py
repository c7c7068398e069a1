"""``armlab model``: the Baxter model, its verification, and its terms at a state."""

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
    positive_int,
)

MANUFACTURER_DAMPING = 0.7


def register(sub) -> None:
    p = sub.add_parser("model", help="the Baxter arm model: joints, limits, masses, spring")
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
    t.add_argument("--q", type=float_list, required=True, metavar="Q1,...,Q7",
                   help="joint angles, rad")
    t.add_argument("--v", type=float_list, default=None, metavar="V1,...,V7",
                   help="joint velocities, rad/s (default 0)")
    add_json_flag(t)
    t.set_defaults(run=run_terms)


def describe_model(arm: str, options) -> dict:
    """Joints, limits, masses and switches of the model, as JSON-ready data."""
    from armlab.models.dynamics import ArmDynamics
    from armlab.models.plant import make_arm_plant

    dyn = ArmDynamics(arm, options)
    plant = make_arm_plant(arm, options)
    joints = []
    for k, name in enumerate(dyn.joint_names):
        joints.append({
            "name": name,
            "lower_rad": float(dyn.lower[k]),
            "upper_rad": float(dyn.upper[k]),
            "velocity_limit_rad_s": float(dyn.velocity_limits[k]),
            "effort_limit_nm": float(dyn.effort_limits[k]),
            "damping_nms_rad": float(dyn.damping[k]),
        })
    links = []
    for name in list(dyn.chain.link_names) + [f"{a}_hand" for a in dyn.chain.arms]:
        body = plant.GetBodyByName(name)
        links.append({"name": name, "mass_kg": body.default_mass(),
                      "com_m": np.asarray(body.default_com()).tolist()})
    # Evidence for the damping default: time constants of M qdd = -B qd at q = 0
    # with the manufacturer's 0.7 N m s/rad on every joint.
    M = dyn.mass_matrix(np.zeros(dyn.n))
    rates = np.linalg.eigvals(np.linalg.solve(M, MANUFACTURER_DAMPING * np.eye(dyn.n))).real
    return {
        "arm": arm,
        "joints": joints,
        "links": links,
        "num_actuators": plant.num_actuators(),
        "total_mass_kg": dyn.total_mass(),
        "hand": options.hand,
        "damping": options.damping,
        "spring": options.spring is not None,
        "spring_params": None if options.spring is None else options.spring.as_dict(),
        "gravity_m_s2": options.gravity,
        "damping_time_constants_s": sorted((1.0 / rates).tolist()),
    }


def run_describe(args) -> int:
    options = model_options_from(args)
    info = describe_model(args.arm, options)
    lines = [f"Baxter {info['arm']} arm: {len(info['joints'])} joints, "
             f"{info['num_actuators']} actuators, moving mass {info['total_mass_kg']:.5f} kg"]
    for j in info["joints"]:
        lines.append(f"  {j['name']:<10} [{j['lower_rad']:+.5f}, {j['upper_rad']:+.5f}] rad  "
                     f"|v| <= {j['velocity_limit_rad_s']} rad/s  |tau| <= "
                     f"{j['effort_limit_nm']} N m  damping {j['damping_nms_rad']}")
    lines.append(f"hand mass {'on' if info['hand'] else 'off'}, damping "
                 f"{'on' if info['damping'] else 'off'}, S1 spring "
                 f"{'on' if info['spring'] else 'off'}, g = {info['gravity_m_s2']} m/s^2")
    emit(args, info, "\n".join(lines))
    return 0


def verify_model(arm: str, options, samples: int, seed: int) -> dict:
    """The figures of ``armlab model verify``."""
    from armlab.verification.dh import dh_report
    from armlab.verification.dynamics_check import verify_dynamics
    from armlab.verification.seed_tables import compare_seed_tables

    start = time.perf_counter()
    result = verify_dynamics(arm, options, samples=samples, seed=seed)
    dh = dh_report(arm, samples=samples, seed=seed)
    result.update(dh)
    result["seed_table_discrepancies"] = compare_seed_tables(arm, dh)
    result["model_options"] = options.describe()
    result["wall_s"] = time.perf_counter() - start
    return result


def run_verify(args) -> int:
    from armlab.io import atomic_write_json

    options = model_options_from(args)
    result = verify_model(args.arm, options, args.samples, args.seed)
    if args.out is not None:
        saved = {k: v for k, v in result.items() if k != "wall_s"}
        atomic_write_json(Path(args.out) / "verify.json", saved)
    worst = max(result["max_rel_err_drake_vs_lagrange"], result["max_rel_err_drake_vs_pinocchio"],
                result["max_rel_err_lagrange_vs_pinocchio"])
    text = "\n".join([
        f"dynamics over {result['samples']} random states ({args.arm} arm):",
        f"  Drake vs Euler-Lagrange   max rel err {result['max_rel_err_drake_vs_lagrange']:.2e}",
        f"  Drake vs Pinocchio        max rel err {result['max_rel_err_drake_vs_pinocchio']:.2e}",
        f"  Lagrange vs Pinocchio     max rel err {result['max_rel_err_lagrange_vs_pinocchio']:.2e}",
        f"  Mdot - 2C skew residual   {result['max_skew_residual']:.2e}",
        f"  min eig M                 {result['min_mass_matrix_eigenvalue']:.3e} kg m^2",
        f"  inverse(forward(tau))     {result['max_rel_err_inverse_forward_drake']:.2e} (Drake)",
        f"DH (Table 2.1): joint offsets {np.round(result['dh_joint_offsets_rad'], 6).tolist()} rad,"
        f" max position error {result['dh_max_position_err_m']:.2e} m",
        f"seed tables: {len(result['seed_table_discrepancies'])} discrepancies"
        " (--json lists them)",
        f"verdict: {'PASS' if worst <= 1e-9 else 'FAIL'} (three-way agreement <= 1e-9)",
    ])
    emit(args, result, text)
    return 0 if worst <= 1e-9 else 1


def run_terms(args) -> int:
    from armlab.models.dynamics import ArmDynamics

    options = model_options_from(args)
    dyn = ArmDynamics(args.arm, options)
    q = dyn.check_q(args.q, "--q")
    v = dyn.check_q(np.zeros(dyn.n) if args.v is None else args.v, "--v")
    result = {
        "q": q, "v": v,
        "mass_matrix": dyn.mass_matrix(q),
        "coriolis_matrix": dyn.coriolis_matrix(q, v),
        "gravity": dyn.gravity(q),
        "gravity_links": dyn.gravity_links(q),
        "spring_term": dyn.spring_term(q),
        "holding_torque": dyn.inverse_dynamics(q, v, np.zeros(dyn.n)),
    }
    text = "\n".join(f"{k}: {np.array2string(np.asarray(x), precision=6)}"
                     for k, x in result.items())
    emit(args, result, text)
    return 0
