"""``armlab delay robust``: the robust design's evidence, part by part
(:mod:`armlab.batch.robust_study`): why the seed's predictor breaks, what the
robust design holds over the box, against the local-impedance baseline."""

from __future__ import annotations

from armlab.commands.options import (
    add_json_flag,
    add_out_option,
    comma_names,
    emit,
    nonnegative_int,
    positive_int,
)

#: armlab.batch.robust_study's (not imported here: ``armlab --help`` stays fast;
#: a test checks they agree)
PARTS = ("growth", "seed", "claims", "check", "box", "tolerance")
DEFAULT_PARTS = ("growth", "seed", "claims", "box")
REALISM = ("friction", "no-friction")


def register_robust(dsub) -> None:
    p = dsub.add_parser("robust", help="robust delay compensation: analysis, claims, the box")
    p.add_argument("--parts", type=comma_names, default=DEFAULT_PARTS, metavar="PART,...",
                   help=f"comma-separated, of {', '.join(PARTS)} (default "
                        f"{','.join(DEFAULT_PARTS)}; tolerance takes ~30 min)")
    p.add_argument("--designs", type=comma_names, default=("robust",), metavar="DESIGN,...",
                   help="the box's designs: robust, impedance, seed (default robust)")
    p.add_argument("--realism", type=comma_names, default=tuple(REALISM), metavar="LEVEL,...",
                   help="the box's plant: friction (0.5 N m s/rad + 0.3 N m, saturation), "
                        "no-friction (default both); noise 1e-3 rad in both")
    p.add_argument("--fast", action="store_true",
                   help="the box's 16 corners only; fewer path points")
    p.add_argument("--interior", type=nonnegative_int, default=8, metavar="K",
                   help="seeded interior points of the full box (default 8)")
    p.add_argument("--seed", type=nonnegative_int, default=0, help="interior points' seed")
    p.add_argument("--workers", type=positive_int, default=2,
                   help="processes for the box's runs (default 2)")
    add_out_option(p)
    add_json_flag(p)
    p.set_defaults(run=run_robust)


def run_robust(args) -> int:
    from armlab.batch.robust_study import RobustStudyConfig, run_robust_study

    config = RobustStudyConfig(parts=args.parts, designs=args.designs, realism=args.realism,
                               fast=args.fast, interior=args.interior, seed=args.seed,
                               workers=args.workers)
    res = run_robust_study(config, args.out).to_json()
    res["files_under"] = str(args.out)
    emit(args, res, _text(res))
    return 0


def _e(x) -> str:
    return "diverged" if x is None else f"{x:.3f}"


def _text(res: dict) -> str:
    lines = []
    if "growth" in res:
        g = res["growth"]["summary"]
        lines.append(f"bare arm's growth rate along the path: median {g['median_1_s']:.2f}, "
                     f"worst {g['worst_1_s']:.2f} 1/s (at t = {g['worst_t_s']:g} s): an error "
                     f"grows x{g['amplification_over_1_s']:.1f} over a 1 s prediction")
    if "seed" in res:
        for E in sorted({r["model_error"] for r in res["seed"]["rows"]}):
            rho = max(r["radius"] for r in res["seed"]["rows"] if r["model_error"] == E)
            lines.append(f"seed loop, mass error {E:+.0%}: largest spectral radius along "
                         f"the path {rho:.4f} ({'unstable' if rho >= 1 else 'stable'})")
    for r in res.get("claims", []):
        v = ("not finite" if r["value"] is None else f"{r['value']:.3g}") if "value" in r else (
            f"{r['status']}" + (f" at {r['diverged_at_s']:.2f} s" if r["diverged_at_s"]
                                else f", max|e| {_e(r['max_abs_error_rad'])} rad (whole run "
                                f"after arrival {_e(r.get('max_abs_error_since_arrival_rad'))})"))
        lines.append(f"claim: {r['case']}: {v}")
    for r in res.get("check", []):
        lines.append(f"check {r['design']} {r.get('model_error', '')}: radius "
                     f"{r['radius']:.4f}; envelope sim {r['sim_envelope_rad'][-1]:.2e} vs "
                     f"linear {r['linear_envelope_rad'][-1]:.2e} rad (last second)")
    for key, b in res.get("box", {}).items():
        for half, s in b["summary"].items():
            lines.append(f"box {key}, {half.replace('_', ' ')} ({s['points']} points): worst "
                         f"{_e(s['worst_rad'])} rad (S0..W1 {_e(s['worst_S0_W1_rad'])}), "
                         f"bound {s['bound_rad']:g}: "
                         f"{'met' if s['all_within'] else 'not met'}; whole run after arrival "
                         f"{_e(s.get('worst_since_arrival_rad'))}; {s.get('poor', 0)} poor, "
                         f"{s['diverged']} diverged")
    for r in res.get("tolerance", []):
        lines.append("tolerance " + ", ".join(f"{k} {v}" for k, v in r.items()))
    lines.append(f"files under {res['files_under']}")
    return "\n".join(lines)
