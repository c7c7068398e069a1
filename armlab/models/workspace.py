"""Workspace of each arm and of both together (Sec. 2.2, Fig. 2.3).

Joint angles are drawn uniformly from each joint's range (Table 2.2, i.e. the URDF
limits), the gripper endpoint is placed by forward kinematics, and volumes are
counted on a voxel grid: a voxel of side ``resolution`` belongs to an arm's workspace
when at least one sample lands in it, and to the common workspace when both arms
reach it. The count converges from below as samples grow (interior voxels fill in)
and overestimates by up to one voxel layer at the boundary; both effects shrink
with the resolution, which is therefore reported beside every volume.
"""

from __future__ import annotations

import numpy as np

from armlab.models.arm import load_arm
from armlab.models.baxter_urdf import ARMS
from armlab.models.kinematics import ArmChainFK
from armlab.models.options import ModelOptions
from armlab.validation import positive_float, positive_int

DEFAULT_SAMPLES = 1_000_000
DEFAULT_RESOLUTION = 0.05


def sample_workspace(samples: int = DEFAULT_SAMPLES, seed: int = 0,
                     options: ModelOptions | None = None) -> dict[str, np.ndarray]:
    """End-effector point clouds (samples, 3) in the base frame: Baxter's two arms
    (keys ``"right"``, ``"left"``), or the one chain of another arm (key ``"arm"``).
    Unbounded (continuous) joints are drawn on [-pi, pi]."""
    samples = positive_int("samples", samples)
    options = options or ModelOptions()
    rng = np.random.default_rng(seed)
    baxter = load_arm("right", options).is_baxter
    clouds = {}
    for arm in (ARMS if baxter else ("arm",)):
        fk = ArmChainFK(arm if baxter else "right", options=options)
        clouds[arm] = fk.positions(rng.uniform(fk.lower, fk.upper, size=(samples, fk.n)))
    return clouds


_OFFSET = 1 << 20  # voxel indices are packed as 21-bit unsigned fields


def _voxels(points: np.ndarray, resolution: float) -> np.ndarray:
    """Sorted unique packed indices of the voxels that contain ``points``."""
    idx = np.floor(points / resolution).astype(np.int64) + _OFFSET
    return np.unique((idx[:, 0] << 42) | (idx[:, 1] << 21) | idx[:, 2])


def _centres(keys: np.ndarray, resolution: float) -> np.ndarray:
    mask = (1 << 21) - 1
    idx = np.column_stack([keys >> 42, (keys >> 21) & mask, keys & mask]) - _OFFSET
    return (idx + 0.5) * resolution


def workspace_volumes(clouds: dict[str, np.ndarray],
                      resolution: float = DEFAULT_RESOLUTION) -> dict:
    """Voxel volumes in m^3 of each cloud's workspace and, for two clouds (Baxter's
    arms), of their intersection."""
    resolution = positive_float("resolution", resolution)
    cells = {arm: _voxels(pts, resolution) for arm, pts in clouds.items()}
    voxel = resolution**3
    out = {f"volume_{arm}_m3": c.size * voxel for arm, c in cells.items()}
    out["resolution_m"] = resolution
    out.update({f"voxels_{arm}": int(c.size) for arm, c in cells.items()})
    if set(cells) == {"right", "left"}:
        common = np.intersect1d(cells["right"], cells["left"], assume_unique=True)
        out["volume_common_m3"] = common.size * voxel
        out["voxels_common"] = int(common.size)
        out["common_voxel_centres"] = _centres(common, resolution)
    else:
        out["common_voxel_centres"] = np.zeros((0, 3))
    return out


def plot_workspace(clouds: dict[str, np.ndarray], common_centres: np.ndarray,
                   max_points: int = 20_000):
    """Figure 2.3 analogue: top and front views of both clouds and the common part."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 5))
    views = (("x", "y", 0, 1, "top view"), ("y", "z", 1, 2, "front view"))
    colours = {"right": "tab:red", "left": "tab:blue", "arm": "tab:green"}
    for ax, (xl, yl, i, j, title) in zip(axes, views):
        for arm, pts in clouds.items():
            sub = pts[:: max(1, len(pts) // max_points)]
            ax.scatter(sub[:, i], sub[:, j], s=0.3, alpha=0.25, c=colours[arm],
                       label=f"{arm} arm", rasterized=True)
        if len(common_centres):
            ax.scatter(common_centres[:, i], common_centres[:, j], s=2, c="k", alpha=0.3,
                       label="common (voxel centres)", rasterized=True)
        ax.set_xlabel(f"{xl} (m)")
        ax.set_ylabel(f"{yl} (m)")
        ax.set_title(title)
        ax.set_aspect("equal")
    axes[0].legend(loc="upper right", markerscale=10, fontsize=8)
    fig.suptitle("Baxter workspace (gripper endpoint), base frame" if "right" in clouds
                 else "Workspace of the end effector, base frame")
    fig.set_layout_engine("tight")
    return fig
