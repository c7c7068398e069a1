"""The reachable workspace (Sec. 2.2, Fig. 2.3): Baxter's two arms and their common
part, or the one chain of another arm."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from armlab.experiments.result import Result
from armlab.io import atomic_save_npz, atomic_savefig, atomic_write_json
from armlab.models.options import ModelOptions
from armlab.models.workspace import (
    DEFAULT_RESOLUTION,
    DEFAULT_SAMPLES,
    plot_workspace,
    sample_workspace,
    workspace_volumes,
)
from armlab.validation import positive_float, positive_int


@dataclass(frozen=True)
class WorkspaceConfig:
    """The reachable workspace of Sec. 2.2 (Fig. 2.3) by sampling and voxel counting.

    Attributes:
        samples: random configurations per arm, uniform in the joint ranges of Table
            2.2 (default 1 000 000).
        seed: random seed.
        resolution: voxel side, m (default 0.05).
        options: the model (default Baxter; any serial arm by ``options.urdf``).

    Raises:
        ArmlabInputError: samples or resolution not positive.
    """

    samples: int = DEFAULT_SAMPLES
    seed: int = 0
    resolution: float = DEFAULT_RESOLUTION
    options: ModelOptions = field(default_factory=ModelOptions)

    def __post_init__(self):
        positive_int("samples", self.samples)
        positive_float("resolution", self.resolution)


@dataclass
class WorkspaceResult(Result):
    """Point clouds, volumes and the JSON record.

    Attributes:
        clouds: end-effector positions per arm, (samples, 3), m, in the world frame.
        common_voxel_centres: centres of the voxels both arms reach, (k, 3), m.
        record: volumes in m^3 (each arm, the common part, and with half the
            samples), samples, seed.
    """

    clouds: dict
    common_voxel_centres: np.ndarray
    record: dict

    @property
    def volumes_m3(self) -> dict:
        """The volumes by name (``right``, ``left``, ``common``, ...), m^3."""
        return {k[len("volume_"):-len("_m3")]: v for k, v in self.record.items()
                if k.startswith("volume_") and k.endswith("_m3") and "half" not in k}


    def write(self, out: str | Path) -> dict:
        """``workspace.png``, ``workspace_points.npz`` and ``workspace.json`` into
        folder ``out``; returns the file names by role."""
        out = Path(out)
        atomic_savefig(plot_workspace(self.clouds, self.common_voxel_centres),
                       out / "workspace.png", dpi=120)
        atomic_save_npz(out / "workspace_points.npz",
                        **{a: c.astype("float32") for a, c in self.clouds.items()})
        # names relative to the folder: the same run gives the same bytes anywhere
        files = {"figure": "workspace.png", "points": "workspace_points.npz",
                 "json": "workspace.json"}
        self.record["files"] = files
        atomic_write_json(out / "workspace.json", self.record)
        return files


def run_workspace(config: WorkspaceConfig = WorkspaceConfig()) -> WorkspaceResult:
    """Sample, place the end effector by batched FK, count voxels (module docstring);
    the volumes with half the samples show how far the count has converged."""
    clouds = sample_workspace(config.samples, config.seed, config.options)
    vol = workspace_volumes(clouds, config.resolution)
    half = workspace_volumes({a: c[: max(1, config.samples // 2)] for a, c in clouds.items()},
                             config.resolution)
    centres = vol.pop("common_voxel_centres")
    record = dict(vol)
    record.update({"samples": config.samples, "seed": config.seed,
                   "end_effector": ("gripper endpoint (<arm>_gripper frame)"
                                    if "right" in clouds else "the chain's end effector")})
    for key in [k for k in vol if k.startswith("volume_")]:
        record[key.replace("_m3", "_half_samples_m3")] = half[key]
    return WorkspaceResult(clouds, centres, record)
