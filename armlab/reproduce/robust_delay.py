"""Report step: robust delay compensation (beyond the seed): why the seed's
predictor breaks at 2 % model error, what the robust design holds over its box,
against the local-impedance baseline, with output delay, and the maps."""

from __future__ import annotations

from armlab.batch.maps import design_map
from armlab.batch.robust_study import RobustStudyConfig, run_robust_study
from armlab.batch.runner import shared_pool
from armlab.batch.store import ResultStore
from armlab.diagrams.delay_config import DelayConfig
from armlab.scoring.delay import window_error
from armlab.experiments.delay_run import DelayRunConfig, run_delay
from armlab.reproduce import Row, StepResult, run_step_sweep, sweeps_show_progress

ORDER = 35
TITLE = "Robust delay compensation (beyond the seed: model error, payload, friction, " \
        "output delay)"
#: wall seconds (--fast, full) on the project's 2-core machine, each measured in one
#: run of the whole job (load ~2, Numba's kernels cached; a first run compiles them)
ESTIMATE_S = (33.2, 154.1)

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
    """Tail max |e| with the whole run after the first torque arrival beside it."""
    if r["status"] == "diverged":
        kind = r["stop_reason"]["kind"] if r.get("stop_reason") else "stopped"
        return f"diverged at {r['diverged_at_s']:.2f} s ({kind})"
    return (f"{'poor: ' if r['status'] == 'poor' else ''}max |e| "
            f"{r['max_abs_error_rad']:.4f} rad over [D + 3 s, 6 s] "
            f"({r['max_abs_error_since_arrival_rad']:.3f} over [D, 6 s])")


def _run(**kw):
    return run_delay(DelayRunConfig(DelayConfig.of(kw.pop("delay", 1.0), **kw),
                                    backend="auto"))


def _ratio_row(item: str, res, free, command: str, seed: str) -> Row:
    """A run's tail max |e| against the delay-free loop's over the SAME window, with
    the whole runs after the first torque arrival beside it."""
    r = res.record
    start = r["error_window_s"][0]
    same = window_error(free.run, start)
    return Row(item, seed, f"{r['max_abs_error_rad'] / same:.2f} over [{start:g}, 6] s "
               f"({r['max_abs_error_rad']:.2e} vs {same:.2e} rad); whole runs "
               f"{r['max_abs_error_since_arrival_rad']:.3f} rad over [D, 6 s] vs "
               f"{free.record['max_abs_error_since_arrival_rad']:.3f} rad", command,
               "target <= 2")


def _box_text(s: dict) -> str:
    if s["diverged"]:
        return f"{s['diverged']} point(s) diverged"
    text = (f"worst {s['worst_rad']:.3f} rad (S0..W1 {s['worst_S0_W1_rad']:.3f}); whole run "
            f"after arrival {s['worst_since_arrival_rad']:.3f} (S0..W1 "
            f"{s['worst_since_arrival_S0_W1_rad']:.3f})")
    return text + (f"; {s['poor']} poor (tail above 0.1 rad)" if s["poor"] else "")


def run(out_dir, fast: bool) -> StepResult:
    # one pool of 2 workers for the box's sweeps and the maps'
    with shared_pool(2) as pool:
        return _run_step(out_dir, fast, pool)


def _run_step(out_dir, fast: bool, pool) -> StepResult:
    out = out_dir
    study = run_robust_study(RobustStudyConfig(
        designs=("robust",) if fast else ("robust", "impedance", "seed"), fast=fast), out,
        progress=sweeps_show_progress(), executor=pool)
    res = study.to_json()
    rows, figures = [], [f for f in study.files if f.endswith(".png")]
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
            rows.append(Row(f"box, {key}, {half.replace('_', ' ')}, {s['points']} points",
                            "-", f"{_box_text(s)}; target <= {s['bound_rad']:g}: "
                            f"{'met' if s['all_within'] else 'not met'}", b["command"],
                            "E -20..20 %, F -10..10 %, D^ 0.9..1.1 D, noise 1e-3 rad"))
    free = _run(delay=0.0, predictor="none")
    rows.append(_ratio_row("exact models, D = 1 s, seed design / delay-free", _run(),
                           free, "armlab delay run --delay 1 --backend auto", "-"))
    rows.append(_ratio_row("exact models, D = 1 s, robust / delay-free", _run(design="robust"),
                           free, "armlab delay run --delay 1 --design robust --backend auto",
                           "-"))
    rows.append(_ratio_row("output delay D = D_o = 0.5 s, exact, robust / delay-free",
                           _run(delay=0.5, design="robust", output_delay=0.5), free,
                           "armlab delay run --delay 0.5 --output-delay 0.5 --design robust "
                           "--backend auto",
                           "future work"))
    data = {"study": res, "delay_free_max_abs_error_rad": free.record["max_abs_error_rad"]}
    for spec, x, y, title in MAPS:
        sweep, folder, report = run_step_sweep(spec + ("-fast" if fast else ""), out / "sweeps",
                                               pool)
        fig = design_map(ResultStore(folder), sweep, out / f"{spec}.png", x, y, title)
        figures.append(fig.name)
        data[spec] = report.as_dict()
    return StepResult(TITLE, rows, figures, data=data)
