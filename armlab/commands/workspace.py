"""``armlab workspace``: both arms' reachable workspace and their common part."""

from __future__ import annotations

import time
from pathlib import Path

from armlab.cli import add_json_flag, add_out_option, emit, nonnegative_int, positive_float, positive_int


def register(sub) -> None:
    from armlab.models.workspace import DEFAULT_RESOLUTION, DEFAULT_SAMPLES

    p = sub.add_parser("workspace", help="workspace point clouds, volumes and figure (Fig. 2.3)")
    p.add_argument("--samples", type=positive_int, default=DEFAULT_SAMPLES,
                   help=f"random configurations per arm (default {DEFAULT_SAMPLES})")
    p.add_argument("--seed", type=nonnegative_int, default=0, help="random seed (default 0)")
    p.add_argument("--resolution", type=positive_float, default=DEFAULT_RESOLUTION,
                   metavar="M", help=f"voxel side, m (default {DEFAULT_RESOLUTION})")
    add_out_option(p)
    add_json_flag(p)
    p.set_defaults(run=run)


def run(args) -> int:
    from armlab.io import atomic_save_npz, atomic_savefig, atomic_write_json
    from armlab.models.workspace import plot_workspace, sample_workspace, workspace_volumes

    start = time.perf_counter()
    clouds = sample_workspace(args.samples, args.seed)
    vol = workspace_volumes(clouds, args.resolution)
    half = workspace_volumes({a: c[: max(1, args.samples // 2)] for a, c in clouds.items()},
                             args.resolution)
    centres = vol.pop("common_voxel_centres")
    result = dict(vol)
    result.update({
        "samples": args.samples,
        "seed": args.seed,
        "end_effector": "gripper endpoint (<arm>_gripper frame)",
        "volume_right_half_samples_m3": half["volume_right_m3"],
        "volume_left_half_samples_m3": half["volume_left_m3"],
        "volume_common_half_samples_m3": half["volume_common_m3"],
    })
    out = Path(args.out)
    fig = plot_workspace(clouds, centres)
    atomic_savefig(fig, out / "workspace.png", dpi=120)
    atomic_save_npz(out / "workspace_points.npz", right=clouds["right"].astype("float32"),
                    left=clouds["left"].astype("float32"))
    # names relative to --out, so the same run gives the same bytes wherever it is written
    result["files"] = {"figure": "workspace.png", "points": "workspace_points.npz",
                       "json": "workspace.json"}
    atomic_write_json(out / "workspace.json", result)
    result["wall_s"] = time.perf_counter() - start
    text = (f"workspace from {args.samples} samples per arm at {args.resolution} m voxels:\n"
            f"  right {result['volume_right_m3']:.3f} m^3, left {result['volume_left_m3']:.3f} m^3,"
            f" common {result['volume_common_m3']:.3f} m^3\n"
            f"  (half the samples: right {result['volume_right_half_samples_m3']:.3f},"
            f" common {result['volume_common_half_samples_m3']:.3f})\n"
            f"  wrote workspace.png, workspace_points.npz, workspace.json under {out}")
    emit(args, result, text)
    return 0
