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

from armlab.models.baxter_urdf import ARMS
from armlab.models.kinematics import ArmChainFK
from armlab.validation import positive_float, positive_int

DEFAULT_SAMPLES = 1_000_000
DEFAULT_RESOLUTION = 0.05


def sample_workspace(samples: int = DEFAULT_SAMPLES, seed: int = 0) -> dict[str, np.ndarray]:
    """End-effector point clouds (samples, 3) of both arms, in the base frame."""
    samples = positive_int("samples", samples)
    rng = np.random.default_rng(seed)
    clouds = {}
    for arm in ARMS:
        fk = ArmChainFK(arm)
        clouds[arm] = fk.positions(rng.uniform(fk.lower, fk.upper, size=(samples, 7)))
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
    """Voxel volumes in m^3 of each arm's workspace and of their intersection."""
    resolution = positive_float("resolution", resolution)
    cells = {arm: _voxels(pts, resolution) for arm, pts in clouds.items()}
    common = np.intersect1d(cells["right"], cells["left"], assume_unique=True)
    voxel = resolution**3
    return {
        "volume_right_m3": cells["right"].size * voxel,
        "volume_left_m3": cells["left"].size * voxel,
        "volume_common_m3": common.size * voxel,
        "resolution_m": resolution,
        "voxels_right": int(cells["right"].size),
        "voxels_left": int(cells["left"].size),
        "voxels_common": int(common.size),
        "common_voxel_centres": _centres(common, resolution),
    }


def plot_workspace(clouds: dict[str, np.ndarray], common_centres: np.ndarray,
                   max_points: int = 20_000):
    """Figure 2.3 analogue: top and front views of both clouds and the common part."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 5))
    views = (("x", "y", 0, 1, "top view"), ("y", "z", 1, 2, "front view"))
    colours = {"right": "tab:red", "left": "tab:blue"}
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
    fig.suptitle("Baxter workspace (gripper endpoint), base frame")
    fig.tight_layout()
    return fig


def workspace_scenario(params: dict, seed: int) -> dict:
    """Batch entry point (kind ``workspace``): volumes for one seed and resolution."""
    clouds = sample_workspace(params["samples"], seed)
    vol = workspace_volumes(clouds, params["resolution"])
    vol.pop("common_voxel_centres")
    return {"status": "ok", **vol}
