"""Report step: real robot conditions (beyond the seed): the robust design's box with
every realistic element on (friction, saturation, rotor inertia, robot-side encoders,
a jittering, lossy network with an unknown clock), the robot-side model with and
without the actuators' rotor inertia, the same box with an unknown payload, and the
map of the robot's observer gain K_I over the encoders' noise
(docs/robot_conditions.md)."""

from __future__ import annotations

from armlab.batch.maps import design_map, observer_gain_map
from armlab.batch.store import ResultStore
from armlab.batch.runner import shared_pool
from armlab.reproduce import Row, StepResult, run_step_sweep

ORDER = 36
TITLE = "Real robot conditions (beyond the seed: friction, rotor inertia, encoders, " \
        "network)"
#: wall seconds (--fast, full) on the project's 2-core machine, each measured in one
#: run of the whole job (load ~2, Numba's kernels cached; a first run compiles them)
ESTIMATE_S = (9.2, 54.9)
#: The box's targets, rad: tail (over [D + 3 s, end]) and whole run.
TAIL_TARGET, WHOLE_TARGET = 0.05, 0.15
#: With an unknown payload of up to 1 kg (no adaptation) the tail's target is looser.
PAYLOAD_TAIL_TARGET = 0.1


def _model(s) -> str:
    label = ("robot model: links + rotors" if s.params["model_rotor_inertia"] != 0.0
             else "robot model: links only")
    payload = s.params.get("payload_kg", 0.0)
    return label + (f", {payload:g} kg payload (unknown)" if payload else "")


def _box_rows(pairs, command: str) -> list:
    """One row per robot-side model (and payload): the worst point against the
    targets (:data:`PAYLOAD_TAIL_TARGET` for the tail where a payload is on)."""
    rows = []
    for label in sorted({_model(s) for s, _ in pairs}):
        sel = [r for s, r in pairs if _model(s) == label]
        ran = [r for r in sel if r["status"] in ("ok", "poor")]
        if len(ran) < len(sel):
            rows.append(Row(f"box, all elements on, {label}", "-",
                            f"{len(sel) - len(ran)} of {len(sel)} points did not run to "
                            f"the end", command, ""))
            continue
        tail = max(r["max_abs_error_rad"] for r in ran)
        whole = max(r["max_abs_error_whole_run_rad"] for r in ran)
        share = max(r.get("peak_torque_share", 0.0) for r in ran)
        under = max((r.get("network") or {}).get("underrun_slots") or 0 for r in ran)
        target = PAYLOAD_TAIL_TARGET if "payload" in label else TAIL_TARGET
        met = tail <= target and whole <= WHOLE_TARGET
        rows.append(Row(f"box, all elements on, {label}, {len(sel)} points",
                        f"tail <= {target:g}, whole run <= {WHOLE_TARGET:g} rad",
                        f"worst tail {tail:.4f} rad, whole run {whole:.4f} rad, peak torque "
                        f"{100 * share:.0f} % of the limit, <= {under} slots uncovered: "
                        f"{'met' if met else 'not met'}", command,
                        "E -20..20 %, F -10..10 %, path held for D (see docs)"))
    return rows


def _gain_rows(pairs, command: str) -> list:
    rows = []
    for bound in sorted({s.params["observer_bound"] for s, _ in pairs}, reverse=True):
        for noise in sorted({s.params["encoder_noise"] for s, _ in pairs}):
            sel = sorted(((s.params["local_observer"], r) for s, r in pairs
                          if s.params["observer_bound"] == bound
                          and s.params["encoder_noise"] == noise), key=lambda p: p[0])
            text = "; ".join(
                f"K_I {k:g}: " + (f"tail {r['max_abs_error_rad']:.3f}, whole "
                                  f"{r['max_abs_error_whole_run_rad']:.3f} rad, peak "
                                  f"{100 * r.get('peak_torque_share', 0.0):.0f} %"
                                  if r["status"] in ("ok", "poor") else r["status"])
                for k, r in sel)
            rows.append(Row(f"observer gain, noise {noise:g} rad, "
                            f"{'bounded by the noise' if bound else 'on every joint'}",
                            "K_I = 200 1/s (no study)", text, command,
                            "peak: worst joint's share of its effort limit"))
    return rows


def run(out_dir, fast: bool) -> StepResult:
    # one pool of 2 workers for the step's sweeps (a pool's start costs ~3 s)
    with shared_pool(2) as pool:
        return _run_step(out_dir, fast, pool)


def _run_step(out_dir, fast: bool, pool) -> StepResult:
    suffix = "-fast" if fast else ""
    rows, figures, data = [], [], {}
    plans = (("robot-box", _box_rows), ("robot-payload", _box_rows),
             ("observer-gain", _gain_rows))
    for name, make_rows in plans:
        sweep, folder, report = run_step_sweep(name + suffix, out_dir / "sweeps", pool)
        store = ResultStore(folder)
        if make_rows is _box_rows:
            fig = design_map(store, sweep, out_dir / f"{name}.png", "model_error",
                             "robot_model_error", "max |e| over (remote, robot-side mass "
                             "error), every realistic element on, D = 1 s", panel=_model)
        else:
            fig = observer_gain_map(store, sweep, out_dir / f"{name}.png",
                                    "the robot's observer gain over the encoders' noise")
        figures.append(fig.name)
        pairs = [(s, store.load(s)["result"]) for s in sweep.scenarios]
        rows += make_rows(pairs, f"armlab sweep {name}{suffix} --workers 2")
        data[name] = report.as_dict()
    return StepResult(TITLE, rows, figures, data=data)
