"""The issue's box, run and tabulated: ``python -m armlab.diagrams.robust_box``.

Prints one JSON line per run (design, E, F, D^/D, payload, noise, friction, status,
max |e| over [D + 3 s, end] on all joints and on S0...W1) and a summary per design:
the worst point, whether every point meets the issue's bound (0.05 rad without
payload, 0.1 rad with), and the same without the wrist roll W2.

The grid: remote link-mass error E in {-20, -10, 0, 10, 20} %, robot-side error F in
{-10, 0, 10} %, D^ in {0.9, 1.0, 1.1} D, payload {0, 1} kg (corners, edges, centre),
plus ``--interior K`` points drawn uniformly inside the box (seeded), all at
D = 1 s with joint noise sigma = 1e-3 rad, friction 0.5 N m s/rad + 0.3 N m and
saturation unless ``--no-friction``.
"""

from __future__ import annotations

import argparse
import itertools
import json

import numpy as np

from armlab.diagrams.robust_delay import RobustDelayConfig
from armlab.diagrams.robust_run import run_robust_case

GRID_E = (-0.2, -0.1, 0.0, 0.1, 0.2)
GRID_F = (-0.1, 0.0, 0.1)
GRID_DH = (0.9, 1.0, 1.1)
GRID_M = (0.0, 1.0)


def box_points(interior: int = 0, seed: int = 0, payloads=GRID_M):
    pts = list(itertools.product(GRID_E, GRID_F, GRID_DH, payloads))
    rng = np.random.default_rng(seed)
    for _ in range(interior):
        pts.append((float(rng.uniform(-0.2, 0.2)), float(rng.uniform(-0.1, 0.1)),
                    float(np.round(rng.uniform(0.9, 1.1), 2)),
                    float(rng.uniform(min(payloads), max(payloads)))))
    return pts


def run_point(design, E, F, dh, m, noise=1e-3, friction=(0.5, 0.3), saturate=True,
              **overrides) -> dict:
    cfg = RobustDelayConfig(design=design, model_error=E, robot_model_error=F,
                            assumed_delay=dh, payload_kg=m, noise=noise,
                            friction=tuple(friction), saturate=saturate, **overrides)
    r, _, _ = run_robust_case(cfg)
    per = r["max_abs_error_per_joint_rad"]
    return {"design": design, "model_error": E, "robot_model_error": F,
            "assumed_delay_ratio": dh, "payload_kg": m, "noise_rad": noise,
            "friction": list(friction), "saturate": saturate, "status": r["status"],
            "diverged_at_s": r["diverged_at_s"], "max_abs_error_rad": r["max_abs_error_rad"],
            "max_abs_error_S0_W1_rad": None if per is None else float(max(per[:6])),
            "max_abs_error_per_joint_rad": per, "wall_s": r["wall_s"]}


def summarize(rows) -> dict:
    def worst(key, sel):
        v = [np.inf if r["status"] != "ok" else r[key] for r in rows if sel(r)]
        return float(max(v)) if v else None

    out = {}
    for name, sel, bound in (("no_payload", lambda r: r["payload_kg"] == 0, 0.05),
                             ("payload", lambda r: r["payload_kg"] > 0, 0.1)):
        w, w6 = worst("max_abs_error_rad", sel), worst("max_abs_error_S0_W1_rad", sel)
        out[name] = {"points": sum(1 for r in rows if sel(r)), "worst_rad": w,
                     "worst_S0_W1_rad": w6, "bound_rad": bound,
                     "all_within": w is not None and w <= bound,
                     "all_within_S0_W1": w6 is not None and w6 <= bound,
                     "diverged": sum(1 for r in rows if sel(r) and r["status"] != "ok")}
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--design", default="robust")
    ap.add_argument("--interior", type=int, default=8)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--no-friction", action="store_true")
    ap.add_argument("--payloads", default="0,1")
    ap.add_argument("--out", default=None, help="write the box maps (PNG) here")
    args = ap.parse_args(argv)
    payloads = tuple(float(x) for x in args.payloads.split(","))
    rows = []
    for E, F, dh, m in box_points(args.interior, args.seed, payloads):
        row = run_point(args.design, E, F, dh, m,
                        friction=(0.0, 0.0) if args.no_friction else (0.5, 0.3),
                        saturate=not args.no_friction)
        rows.append(row)
        print(json.dumps(row), flush=True)
    print(json.dumps({"summary": summarize(rows), "design": args.design,
                      "friction": not args.no_friction}))
    if args.out:
        write_maps(rows, args.out, args.design, "" if args.no_friction else "_friction")


def write_maps(rows, out: str, design: str, tag: str = "") -> None:
    """The (E, F) maps of the grid points: worst over D^ and payload, and at D^ = D."""
    from armlab.diagrams.robust_study import _figure_box

    grid = [r for r in rows if r["model_error"] in GRID_E
            and r["robot_model_error"] in GRID_F and r["assumed_delay_ratio"] in GRID_DH]
    _figure_box(grid, out, design, f"box_{design}{tag}",
                f"{design}{tag.replace('_', ' ')}: worst max|e| over D^ in [0.9, 1.1] D, payload")
    _figure_box([r for r in grid if r["assumed_delay_ratio"] == 1.0], out, design,
                f"box_{design}{tag}_exact_delay",
                f"{design}{tag.replace('_', ' ')}: worst max|e| at D^ = D, over payload")


if __name__ == "__main__":
    main()
