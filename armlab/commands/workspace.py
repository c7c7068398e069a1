"""``armlab workspace``: the arms' reachable workspace (and Baxter's common part)."""

from __future__ import annotations

import time

from armlab.commands.options import (
    add_json_flag,
    add_model_options,
    add_out_option,
    emit,
    model_options_from,
    nonnegative_int,
    positive_float,
    positive_int,
)

DEFAULT_SAMPLES = 1_000_000  # armlab.models.workspace's; kept here so --help needs no Drake
DEFAULT_RESOLUTION = 0.05


def register(sub) -> None:
    p = sub.add_parser("workspace", help="workspace point clouds, volumes and figure (Fig. 2.3)")
    p.add_argument("--samples", type=positive_int, default=DEFAULT_SAMPLES,
                   help=f"random configurations per arm (default {DEFAULT_SAMPLES})")
    p.add_argument("--seed", type=nonnegative_int, default=0, help="random seed (default 0)")
    p.add_argument("--resolution", type=positive_float, default=DEFAULT_RESOLUTION,
                   metavar="M", help=f"voxel side, m (default {DEFAULT_RESOLUTION})")
    add_model_options(p, arms=("right",))
    add_out_option(p)
    add_json_flag(p)
    p.set_defaults(run=run)


def run(args) -> int:
    from armlab.experiments.workspace import WorkspaceConfig, run_workspace

    start = time.perf_counter()
    r = run_workspace(WorkspaceConfig(args.samples, args.seed, args.resolution,
                                      model_options_from(args)))
    r.write(args.out)
    result = r.to_json()
    result["wall_s"] = time.perf_counter() - start
    vols = ", ".join(f"{k} {v:.3f} m^3" for k, v in r.volumes_m3.items())
    half = ", ".join(f"{k[len('volume_'):-len('_half_samples_m3')]} {v:.3f}"
                     for k, v in result.items() if k.endswith("_half_samples_m3"))
    text = (f"workspace from {args.samples} samples per arm at {args.resolution} m voxels:\n"
            f"  {vols}\n  (half the samples: {half})\n"
            f"  wrote workspace.png, workspace_points.npz, workspace.json under {args.out}")
    emit(args, result, text)
    return 0
