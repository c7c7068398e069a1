"""Report step: robust delay compensation (issue 11, beyond the seed): why the seed's
predictor breaks at 2 % model error, what the robust design holds over the issue's box,
against the local-impedance baseline, with output delay, and the maps."""

from __future__ import annotations

from armlab.batch.maps import design_map
from armlab.batch.robust_study import RobustStudyConfig, run_robust_study
from armlab.batch.runner import run_sweep
from armlab.batch.spec import load_sweep
from armlab.batch.store import ResultStore
from armlab.diagrams.delay_config import DelayConfig
from armlab.experiments.delay_run import DelayRunConfig, run_delay
from armlab.reproduce import Row, StepResult

ORDER = 35
TITLE = "Robust delay compensation (beyond the seed: model error, payload, friction, " \
        "output delay)"

#: (spec, x, y, title) of the maps.
MAPS = (("robust-delay-error", "delay", "model_error", "max |e| over (D, remote mass error)"),
        ("robust-delay-payload", "delay", "payload_kg", "max |e| over (D, unknown payload)"),
        ("robust-assumed-error", "assumed_delay_factor", "model_error",
         "max |e| over (D^ / D, remote mass error), D = 1 s"),
        ("robust-error-robot", "model_error", "robot_model_error",
         "max |e| over (remote, robot-side mass error), D = 1 s"),
        ("robust-noise", "noise", "model_error", "max |e| over (noise, remote mass error), "
                                                 "D = 1 s"))


def _e(r: dict) -> str:
    if r["status"] != "ok":
        return f"diverged at {r['diverged_at_s']:.2f} s"
    return f"max |e| {r['max_abs_error_rad']:.4f} rad"


def _run(**kw) -> dict:
    return run_delay(DelayRunConfig(DelayConfig(kw.pop("delay", 1.0), **kw))).record


def run(out_dir, fast: bool) -> StepResult:
    out = out_dir / "robust_delay"
    study = run_robust_study(RobustStudyConfig(
        designs=("robust",) if fast else ("robust", "impedance", "seed"), fast=fast), out)
    res = study.to_json()
    rows, figures = [], [f"robust_delay/{f}" for f in study.files if f.endswith(".png")]
    g = res["growth"]["summary"]
    cmd = "armlab delay robust" + (" --fast" if fast else "")
    rows.append(Row("why the seed breaks: the bare arm's growth rate along the path",
                    "ISS: robust to model error (Sec. 3.2.3)",
                    f"median {g['median_1_s']:.2f}, worst {g['worst_1_s']:.2f} 1/s: an error "
                    f"grows x{g['amplification_over_1_s']:.1f} over the 1 s horizon", cmd,
                    "the gravity-loaded arm is open-loop unstable; the roll-out integrates a "
                    "model error open loop over D"))
    seed_rows = res["seed"]["rows"]
    radius = {E: max(r["radius"] for r in seed_rows if r["model_error"] == E)
              for E in sorted({r["model_error"] for r in seed_rows})}
    rows.append(Row("seed loop's spectral radius (linearized, D = 1 s, worst on the path)",
                    "stable (ISS)", ", ".join(f"E {E:+.0%}: {v:.4f}" for E, v in
                                              radius.items()), cmd,
                    "> 1 is unstable; the simulations agree (below)"))
    claims = {r["case"]: r for r in res["claims"]}
    for case in ("seed, E = +2 %", "seed, 1 kg payload", "robust, 1 kg payload"):
        r = claims[case]
        rows.append(Row(f"D = 1 s, {case}", "tracks (the seed's robustness claim)"
                        if case.startswith("seed") else "-",
                        _e(r), f"armlab delay run --delay 1 --design {case.split(',')[0]}"
                        + (" --model-error 0.02" if "2 %" in case else " --payload 1"), ""))
    for key, b in res["box"].items():
        for half, s in b["summary"].items():
            worst = "a point diverged" if s["diverged"] else \
                f"worst {s['worst_rad']:.3f} rad (S0..W1 {s['worst_S0_W1_rad']:.3f})"
            rows.append(Row(f"box, {key}, {half.replace('_', ' ')}, {s['points']} points",
                            "-", f"{worst}; target <= {s['bound_rad']:g}: "
                            f"{'met' if s['all_within'] else 'not met'}", b["command"],
                            "E -20..20 %, F -10..10 %, D^ 0.9..1.1 D, noise 1e-3 rad"))
    free = _run(delay=0.0, predictor="none")["max_abs_error_rad"]
    exact = _run(design="robust")
    out_d = _run(delay=0.5, design="robust", output_delay=0.5)
    rows.append(Row("exact models, D = 1 s, robust / delay-free", "1.11 (seed design)",
                    f"{exact['max_abs_error_rad'] / free:.2f}", "armlab delay run --delay 1 "
                    "--design robust", "target <= 2"))
    rows.append(Row("output delay D = D_o = 0.5 s, exact, robust / delay-free",
                    "future work", f"{out_d['max_abs_error_rad'] / free:.2f}",
                    "armlab delay run --delay 0.5 --output-delay 0.5 --design robust",
                    "target <= 2"))
    data = {"study": res, "delay_free_max_abs_error_rad": free}
    for spec, x, y, title in MAPS:
        sweep = load_sweep(spec + ("-fast" if fast else ""))
        folder = out / "sweeps" / sweep.name
        report = run_sweep(sweep, folder, workers=2, progress=False)
        fig = design_map(ResultStore(folder), sweep, out / f"{spec}.png", x, y, title)
        figures.append(f"robust_delay/{fig.name}")
        data[spec] = report.as_dict()
    return StepResult(TITLE, rows, figures, data=data)
