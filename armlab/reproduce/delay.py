"""Report step: input delay and predictor feedback on the 7-DOF arm (Chapter 3)."""

from __future__ import annotations

from armlab.diagrams.delay_config import DelayConfig
from armlab.experiments.delay_run import DelayRunConfig, run_delay
from armlab.experiments.delay_study import DelayStudyConfig, run_delay_study
from armlab.reproduce import Row, StepResult, command_text

ORDER = 30
TITLE = "Input delay and predictor feedback, 7-DOF arm (Chapter 3)"
#: wall seconds (--fast, full) on the project's 2-core machine, each measured in one
#: run of the whole job (load ~2, Numba's kernels cached; a first run compiles them)
ESTIMATE_S = (8.9, 13.5)


def _fmt(x, spec=".2e"):
    return "n/a" if x is None else format(x, spec)


def _status(r: dict) -> str:
    """The status with the tail max |e| and, beside it, the whole run after the first
    torque arrival; "poor" says which bound it is above."""
    if r["status"] == "diverged":
        return f"diverged at {r['diverged_at_s']:.2f} s ({r['stop_reason']['kind']})"
    text = (f"{r['status']}, max |e| {_fmt(r['max_abs_error_rad'])} rad over [D + 3 s, 6 s] "
            f"({_fmt(r['max_abs_error_since_arrival_rad'])} over [D, 6 s])")
    return text + (f": {r['status_reason']}" if r["status"] == "poor" else "")


def run(out_dir, fast: bool) -> StepResult:
    parts = "margin,sweep,scenarios" if fast else "margin,sweep,scenarios,robustness"
    argv = ["delay", "study", "--parts", parts, "--out", str(out_dir)]
    study = run_delay_study(DelayStudyConfig(tuple(parts.split(","))))
    study.write(out_dir)
    res = study.to_json()
    cmd = command_text(argv)
    rows = []
    margin = res["delay_margin"]
    unc = {r["delay_s"]: r for r in res["uncompensated"]}
    rows.append(Row("delay margin of kappa (3.72), no predictor", "not stated",
                    f"predicted {margin['sampled_margin_s']:.2f} s (sampled, worst mode on the "
                    f"path; {margin['continuous_margin_s']:.3f} s continuous); simulated: "
                    f"stable up to {res['uncompensated_largest_stable_s']:g} s, unstable from "
                    f"{res['uncompensated_smallest_unstable_s']:g} s", cmd,
                    f"gains alpha = beta = {margin['alpha']:g} 1/s chosen for a 0.1 s margin; "
                    "the seed's gains are not stated"))
    seed_unc = {0.01: "tracks, larger torques", 0.02: "unstable", 0.04: "unstable"}
    for d, says in seed_unc.items():
        rows.append(Row(f"no predictor, D = {d:g} s (Figs. 3.3-3.4)", says, _status(unc[d]), cmd,
                        "with our gains the loop tolerates 0.13 s; the seed's boundary "
                        "(0.01-0.02 s) corresponds to gains of about 30 1/s"
                        if unc[d]["status"] != "diverged" else ""))
    for d in (0.01, 0.02, 0.04):
        folder = out_dir / f"gains30_D{d:g}"
        argv30 = ["delay", "run", "--delay", f"{d:g}", "--predictor", "none", "--alpha", "30",
                  "--beta", "30", "--backend", "auto", "--out", str(folder)]
        run30 = run_delay(DelayRunConfig(DelayConfig.of(d, "none", alpha=30.0, beta=30.0),
                                         backend="auto"))
        run30.write(folder)
        r30 = run30.to_json()
        rows.append(Row(f"no predictor, D = {d:g} s, gains alpha = beta = 30 1/s",
                        seed_unc[d], _status(r30), command_text(argv30),
                        "with stiffer gains the seed's pattern appears: the delay margin "
                        "shrinks below 0.02 s"))
    scen = {r["scenario"]: r for r in res["scenarios"]}
    free = scen["delay-free"]
    rows.append(Row("delay-free loop", "-", _status(free), cmd, "the reference of the target"))
    for d in (0.8, 0.9, 1.0):
        for p in ("rollout", "integral", "none"):
            r = scen[f"{p}, D = {d:g} s"]
            seed = ("no torque before t = D, peak at t = D, errors converge after ~4 s"
                    if p != "none" else "- (not shown)")
            ours = _status(r)
            if r["status"] != "diverged":
                ours += (f"; peak torque at t = {r['peak_torque_time_s']:.2f} s, "
                         f"S1 {r['peak_torque_Nm'][1]:.0f} N m")
            note = {"rollout": "forward roll-out of the model over the input buffer (3.8)",
                    "integral": "recursive integral (3.8), numerically unstable as printed "
                                "over long runs (a test shows it)",
                    "none": "kappa without predictor, aimed at q_des(t)"}[p]
            rows.append(Row(f"{p} predictor, D = {d:g} s (Figs. 3.5-3.10)", seed, ours, cmd, note))
    target = res["target_D1"]["rollout"]
    rows.append(Row("target: D = 1 s, exact model, max |e| vs delay-free over the same "
                    "window [4, 6] s", "-",
                    f"ratio {target['ratio']:.2f} (target <= {target['target_ratio']:g}); "
                    f"whole runs {target['max_abs_error_since_arrival_rad']:.3f} rad over "
                    f"[D, 6 s] vs {target['delay_free_since_arrival_rad']:.3f} rad", cmd,
                    "the delayed loop starts its transient at t = D with the error built "
                    "up while it waited for the first torque"))
    if "robustness" in res:
        for r in res["robustness"]:
            if ", D = 1 s," in r["scenario"] and r["predictor"] == "rollout":
                rows.append(Row(f"robustness: {r['scenario']}", "robust (ISS, Sec. 3.2.3)",
                                _status(r), cmd,
                                "the gains the delay margin allows leave little room; a "
                                "linearized analysis shows 10 % delay mismatch unstable at "
                                "D = 1 s"))
    figures = [n for n in ("delay_margin.png", "uncompensated_joint_paths.png",
                                      "uncompensated_torques.png", "rollout_joint_paths.png",
                                      "rollout_torques.png", "rollout_errors_D1.png",
                                      "prediction_error.png")]
    figures = [f for f in figures if (out_dir / f).exists()]
    data = dict(res)
    return StepResult(TITLE, rows, figures, data=data)
