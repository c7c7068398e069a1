"""Report step: adaptive delay compensation (beyond the seed: its
future work "a nonlinear adaptive time-delay control scheme"): fixed wrong model vs the
BaLSI-updated model vs the exact one, in the seed design and the robust one."""

from __future__ import annotations

from armlab.batch.maps import design_map
from armlab.batch.runner import shared_pool
from armlab.batch.store import ResultStore
from armlab.experiments.delay_adaptive import AdaptiveStudyConfig, run_adaptive_study
from armlab.io import write_result_json
from armlab.reproduce import Row, StepResult, run_step_sweep

ORDER = 37
TITLE = "Adaptive delay compensation: BaLSI inside the predictor (beyond the seed)"
#: wall seconds (--fast, full) on the project's 2-core machine, each measured in one
#: run of the whole job (load ~2, Numba's kernels cached; a first run compiles them)
ESTIMATE_S = (18.9, 68.3)


def _e(r: dict) -> str:
    """Last-2-s max |e| with the whole run after the first torque arrival beside it;
    "poor" when the tail is above the ok bound."""
    if r["status"] == "diverged":
        return f"diverged at {r['diverged_at_s']:.2f} s ({r['stop_reason']['kind']})"
    return (f"{'poor: ' if r['status'] == 'poor' else ''}last 2 s max |e| "
            f"{r['max_abs_error_last_2s_rad']:.4f} rad (whole run after arrival "
            f"{r['max_abs_error_since_arrival_rad']:.3f})")


def run(out_dir, fast: bool) -> StepResult:
    # one pool of 2 workers for the study's runs and the map's sweep
    with shared_pool(2) as pool:
        return _run_step(out_dir, fast, pool)


def _run_step(out_dir, fast: bool, pool) -> StepResult:
    out = out_dir
    config = AdaptiveStudyConfig(delays=(1.0,) if fast else (0.5, 0.8, 1.0))
    rows_ = run_adaptive_study(config, executor=pool)
    write_result_json(out / "adaptive_study.json", {"rows": rows_})
    rows = []
    for r in rows_:
        if r["adaptive"] == "exact":
            continue
        exact = next(x for x in rows_ if x["adaptive"] == "exact" and x["delay_s"] ==
                     r["delay_s"] and x["design"] == r["design"] and
                     x["model_error"] == r["model_error"])
        pred = ""
        if r["adaptive"] == "balsi" and r.get("torque_prediction_rel") is not None:
            # relative to the part identified, against the plant with its payload (and
            # against the arm the local loop presents, where there is one)
            shown = r.get("torque_prediction_rel_presented")
            pred = (f"; torque prediction {100 * r['torque_prediction_rel']:.2f} % of the "
                    "identified torque" + ("" if shown is None else
                                           f" ({100 * shown:.2f} % of the presented arm)")
                    + f", {len(r['trigger_times_s'])} events")
        rows.append(Row(f"D = {r['delay_s']:g} s, {r['design']}, E {r['model_error']:+.0%}, "
                        f"1 kg payload, adaptive {r['adaptive']}",
                        "future work" if r["adaptive"] == "balsi" else "-",
                        _e(r) + pred + f" (exact model: {_e(exact)})",
                        f"armlab delay run --delay {r['delay_s']:g} --design {r['design']} "
                        f"--model-error {r['model_error']:g} --payload 1"
                        + (" --adaptive" if r["adaptive"] == "balsi" else ""), ""))
    sweep, folder, report = run_step_sweep("adaptive-delay-error" + ("-fast" if fast else ""),
                                           out / "sweeps", pool)
    fig = design_map(ResultStore(folder), sweep, out / "adaptive-delay-error.png", "delay",
                     "model_error", "max |e| over (D, remote mass error), 1 kg payload, with "
                     "and without adaptation")
    return StepResult(TITLE, rows, [fig.name],
                      data={"rows": rows_, "sweep": report.as_dict()})
