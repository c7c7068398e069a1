"""Report step: the Baxter model (Sec. 2.1-2.2), verification and workspace."""

from __future__ import annotations

from armlab.reproduce import Row, StepResult

ORDER = 10
TITLE = "Baxter model and workspace (Chapter 2, Sec. 2.1-2.2)"


def run(out_dir, fast: bool) -> StepResult:
    from armlab.commands.model import verify_model
    from armlab.io import atomic_savefig
    from armlab.models.options import ModelOptions
    from armlab.models.workspace import plot_workspace, sample_workspace, workspace_volumes

    samples = 50 if fast else 200
    v = verify_model("right", ModelOptions(), samples=samples, seed=0)
    v.pop("wall_s")  # the step's JSON holds results only; timing goes to the summary
    worst = max(v["max_rel_err_drake_vs_lagrange"], v["max_rel_err_drake_vs_pinocchio"],
                v["max_rel_err_lagrange_vs_pinocchio"])
    ws_samples = 200_000 if fast else 1_000_000
    clouds = sample_workspace(ws_samples, seed=0)
    vol = workspace_volumes(clouds, 0.05)
    centres = vol.pop("common_voxel_centres")
    atomic_savefig(plot_workspace(clouds, centres), out_dir / "workspace.png", dpi=110)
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
