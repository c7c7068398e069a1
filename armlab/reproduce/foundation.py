"""Report step: the Baxter model (Sec. 2.1-2.2), verification and workspace."""

from __future__ import annotations

from armlab.experiments.model import VerifyConfig, verify_model
from armlab.experiments.workspace import WorkspaceConfig, run_workspace
from armlab.io import atomic_savefig
from armlab.models.workspace import plot_workspace
from armlab.reproduce import Row, StepResult

ORDER = 10
TITLE = "Baxter model and workspace (Chapter 2, Sec. 2.1-2.2)"
#: wall seconds (--fast, full) on the project's 2-core machine, each measured in one
#: run of the whole job (load ~2, Numba's kernels cached; a first run compiles them)
ESTIMATE_S = (1.7, 4.7)


def run(out_dir, fast: bool) -> StepResult:

    samples = 50 if fast else 200
    verified = verify_model(VerifyConfig(samples=samples, seed=0))
    v = dict(verified.record)  # results only; timing goes to the summary
    worst = verified.worst_disagreement
    ws_samples = 200_000 if fast else 1_000_000
    ws = run_workspace(WorkspaceConfig(ws_samples, 0, 0.05))
    vol = {k: x for k, x in ws.record.items()
           if k.startswith(("volume_", "voxels_", "resolution")) and "half" not in k}
    atomic_savefig(plot_workspace(ws.clouds, ws.common_voxel_centres),
                   out_dir / "workspace.png", dpi=110)
    kinds = {}
    for d in v["seed_table_discrepancies"]:
        kinds[d["kind"]] = kinds.get(d["kind"], 0) + 1
    rows = [
        Row("Model verification (Fig. 2.4)", "measured vs model torques agree (plot only)",
            f"Drake / Euler-Lagrange / Pinocchio agree to {worst:.1e} over {samples} states",
            f"armlab model verify --samples {samples}",
            "no robot here: three independent computations replace the measurement"),
        Row("Table 2.1 DH parameters", "theta offsets all 0",
            f"theta2 needs +pi/2; hand position error {v['dh_max_position_err_m']:.1e} m",
            "armlab model verify", "d3, d5, d7 printed to 0.1 mm"),
        Row("Tables 2.1-2.4 as printed", "-",
            f"{len(v['seed_table_discrepancies'])} discrepancies: "
            + ", ".join(f"{n} {k}" for k, n in sorted(kinds.items())),
            "armlab model verify --json", "listed in full in foundation.json"),
        Row("Workspace volumes (Fig. 2.3)", "figure only, no volumes",
            f"right {vol['volume_right_m3']:.2f}, left {vol['volume_left_m3']:.2f}, "
            f"common {vol['volume_common_m3']:.2f} m^3 (0.05 m voxels, {ws_samples} samples)",
            f"armlab workspace --samples {ws_samples}",
            "voxel count, a lower bound that still grows with samples"),
    ]
    return StepResult(TITLE, rows, ["workspace.png"], data={"verify": v, "workspace": vol})
