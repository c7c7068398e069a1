"""``armlab delay``: input delay and predictor feedback on the 7-DOF arm (Chapter 3).

``armlab delay run`` simulates one case and writes its figures, ``run.json`` and the
logs; ``armlab delay study`` runs the uncompensated sweep, the predictor scenarios,
the robustness cases and the numerical studies in one table. A diverged run is a
result (exit 0): it is stopped as soon as divergence is certain and still writes its
figures and JSON.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from armlab.cli import add_json_flag, add_out_option, emit, nonnegative_int, positive_float

PREDICTOR_CHOICES = ("none", "rollout", "integral")
SEED_FINDINGS = {
    "uncompensated": "seed Figs. 3.3-3.4 (robot): D = 0.01 s tracks with larger torques; "
                     "D = 0.02 s and 0.04 s unstable",
    "predictor": "seed Figs. 3.5-3.10 (robot): D = 0.8, 0.9, 1.0 s with predictor: no torque "
                 "before t = D, torques peak at t = D, errors converge to zero after about 4 s",
}


def _float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be a finite number, got {text!r}")
    return value


def _add_case_options(p) -> None:
    p.add_argument("--predictor", default="rollout", choices=PREDICTOR_CHOICES,
                   help="predictor scheme (default rollout)")
    p.add_argument("--duration", type=positive_float, default=6.0, metavar="S",
                   help="simulated seconds (default 6, the path's length)")
    p.add_argument("--model-error", type=_float, default=0.0, metavar="F",
                   help="relative error of the controller's/predictor's link masses, e.g. "
                        "0.1 for +10 %% (must be > -1)")
    p.add_argument("--payload", type=_float, default=0.0, metavar="KG",
                   help="unmodelled payload on the plant's gripper, kg")
    p.add_argument("--assumed-delay", type=_float, default=None, metavar="D2",
                   help="the delay the predictor assumes (default: the true delay)")
    p.add_argument("--noise", type=_float, default=0.0, metavar="SIGMA",
                   help="std of joint-angle measurement noise, rad (velocity: differenced)")
    p.add_argument("--seed", type=nonnegative_int, default=0, help="noise seed (default 0)")
    p.add_argument("--alpha", type=_float, default=None, help="alpha of (3.4), 1/s (default 5)")
    p.add_argument("--beta", type=_float, default=None, help="beta of (3.72), 1/s (default 5)")
    p.add_argument("--method", default=None,
                   help="predictor integration: heun2 (roll-out default), heun, midpoint, rk4 "
                        "(integral default), euler, symplectic_euler")
    p.add_argument("--substeps", type=nonnegative_int, default=None,
                   help="predictor steps per control period (default 1)")
    p.add_argument("--resync", type=nonnegative_int, default=0, metavar="K",
                   help="integral predictor: re-anchor its window on a roll-out from the "
                        "measured state every K steps (default 0: (3.8) as printed)")
    p.add_argument("--initial-input", default="hold", choices=("hold", "zero"),
                   help="what the delay line holds for t < D (default: holding torque)")


def register(sub) -> None:
    p = sub.add_parser("delay", help="input delay and predictor feedback (seed Chapter 3)")
    dsub = p.add_subparsers(dest="delay_command", metavar="SUBCOMMAND", parser_class=type(p))
    dsub.required = True
    r = dsub.add_parser("run", help="one delayed closed loop: status, errors, torques, figures")
    r.add_argument("--delay", type=_float, required=True, metavar="D",
                   help="input delay, s (a multiple of the 0.01 s control period)")
    _add_case_options(r)
    add_out_option(r)
    add_json_flag(r)
    r.set_defaults(run=run_one)
    s = dsub.add_parser("study", help="uncompensated sweep, predictor scenarios, robustness")
    s.add_argument("--parts", default="all",
                   help="comma-separated: margin,sweep,scenarios,robustness,prediction,"
                        "equivalence,integration (default all)")
    add_out_option(s)
    add_json_flag(s)
    s.set_defaults(run=run_study)


def _case_kwargs(args) -> dict:
    if args.substeps == 0:
        from armlab.errors import ArmlabInputError

        raise ArmlabInputError("--substeps must be >= 1, got 0")
    return {"model_error": args.model_error, "payload_kg": args.payload,
            "assumed_delay": args.assumed_delay, "noise": args.noise, "seed": args.seed,
            "alpha": args.alpha, "beta": args.beta, "predictor_method": args.method,
            "predictor_substeps": args.substeps, "initial_input": args.initial_input,
            "predictor_resync": args.resync}


def _validate_case(delay, kwargs, duration):
    """Every check that :func:`make_delay_diagram` and the run make, before any work."""
    from armlab.controllers.predictor import METHODS
    from armlab.diagrams.delay import DEFAULT_PERIOD, delay_steps
    from armlab.diagrams.delay_study import check_case
    from armlab.diagrams.pick_place_path import DURATION
    from armlab.errors import ArmlabInputError

    delay_steps("delay", delay, DEFAULT_PERIOD)
    if kwargs.get("assumed_delay") is not None:
        delay_steps("assumed delay", kwargs["assumed_delay"], DEFAULT_PERIOD)
    check_case(delay, duration, DURATION)
    if kwargs.get("model_error", 0.0) <= -1.0:
        raise ArmlabInputError(f"model error must be > -1 (-100 %), got {kwargs['model_error']!r}")
    if kwargs.get("noise", 0.0) < 0:
        raise ArmlabInputError(f"noise must be >= 0 rad, got {kwargs['noise']!r}")
    if kwargs.get("payload_kg", 0.0) < 0:
        raise ArmlabInputError(f"payload must be >= 0 kg, got {kwargs['payload_kg']!r}")
    method = kwargs.get("predictor_method")
    if method is not None and method not in METHODS:
        raise ArmlabInputError(f"unknown predictor method {method!r}; choose from "
                               f"{', '.join(METHODS)}")


def _save_run(out: Path, stem: str, run) -> None:
    from armlab.io import atomic_save_npz

    atomic_save_npz(out / f"{stem}.npz", t=run.t, x=run.x, q_des=run.q_des, t_hold=run.t_hold,
                    commanded_torque=run.commanded, applied_torque=run.applied,
                    prediction=run.prediction)


def run_one(args) -> int:
    from armlab.diagrams import delay_figures as figs
    from armlab.diagrams.delay_study import run_case
    from armlab.io import atomic_write_json

    kwargs = _case_kwargs(args)
    _validate_case(args.delay, kwargs, args.duration)
    result, run, exp = run_case(args.delay, args.predictor, args.duration, **kwargs)
    out = Path(args.out)
    label = f"D = {args.delay:g} s, predictor {args.predictor}"
    files = [
        figs.joint_paths([(label, run)], out / "joint_paths.png", f"Joint paths, {label}"),
        figs.torques([(label, run)], out / "torques.png", f"Applied torques, {label}"),
        figs.tracking_errors(run, out / "tracking_errors.png", f"Tracking errors, {label}"),
    ]
    if args.predictor != "none":
        files.append(figs.prediction_errors([(label, run, args.delay)],
                                            out / "prediction_error.png",
                                            f"Prediction error, {label}"))
    _save_run(out, "run", run)
    result["files"] = [Path(f).name for f in files] + ["run.npz", "run.json"]
    result["out"] = str(out)
    # wall times and the folder vary from run to run: the file keeps what a seed fixes
    saved = {k: v for k, v in result.items()
             if k not in ("wall_s", "build_and_run_wall_s", "out")}
    atomic_write_json(out / "run.json", saved)
    emit(args, result, _run_text(result))
    return 0


def _fmt(x, spec=".3e"):
    return "n/a" if x is None else format(x, spec)


def _run_text(r: dict) -> str:
    lines = [f"D = {r['delay_s']:g} s, predictor {r['predictor']}: {r['status']}"
             + (f" at t = {r['diverged_at_s']:.3f} s ({r['divergence_reason']})"
                if r["status"] != "ok" else ""),
             f"  max |e| over [D + 3 s, end] = {_fmt(r['max_abs_error_rad'])} rad, "
             f"rms {_fmt(r['rms_error_rad'])} rad",
             "  peak torque (N m): " + ", ".join(f"{x:.1f}" for x in r["peak_torque_Nm"] or []),
             f"  wall {r['wall_s']:.2f} s; files under {r['out']}"]
    return "\n".join(lines)


# -- the study -------------------------------------------------------------------

UNCOMPENSATED_SEED = (0.0, 0.01, 0.02, 0.04)
UNCOMPENSATED_FINE = (0.06, 0.08, 0.10, 0.11, 0.12, 0.13, 0.14, 0.15, 0.20)
PREDICTOR_DELAYS = (0.8, 0.9, 1.0)
ROBUSTNESS = (
    ("model error +10 %", {"model_error": 0.10}),
    ("model error -10 %", {"model_error": -0.10}),
    ("payload 0.5 kg", {"payload_kg": 0.5}),
    ("assumed delay 0.9 D", {"assumed_delay_factor": 0.9}),
    ("assumed delay 1.1 D", {"assumed_delay_factor": 1.1}),
    ("noise 1e-4 rad", {"noise": 1e-4}),
    ("noise 1e-3 rad", {"noise": 1e-3}),
)
#: Delays of the roll-out's robustness cases: the issue's 1 s, and shorter ones to show
#: how the sensitivity to mismatch grows with D.
ROBUSTNESS_DELAYS = (0.2, 0.5, 1.0)
PARTS = ("margin", "sweep", "scenarios", "robustness", "prediction", "equivalence",
         "integration")


def _scheme(label: str, delay: float) -> tuple[str, dict]:
    """(predictor, options) of a study label: ``integral+resync`` re-anchors once a
    window (every N steps), ``integral+resync10`` every 10 steps."""
    if label == "integral+resync":
        return "integral", {"predictor_resync": int(round(delay / 0.01))}
    if label == "integral+resync10":
        return "integral", {"predictor_resync": 10}
    return label, {}


def _row(result: dict, **extra) -> dict:
    keys = ("delay_s", "predictor", "status", "diverged_at_s", "divergence_reason",
            "max_abs_error_rad", "rms_error_rad", "max_abs_error_whole_run_rad",
            "peak_torque_Nm", "peak_torque_time_s", "max_prediction_error", "wall_s",
            "model_error", "payload_kg", "assumed_delay_s", "noise_rad")
    row = {k: result.get(k) for k in keys}
    row.update(extra)
    return row


def run_study(args) -> int:
    from armlab.diagrams import delay_figures as figs
    from armlab.diagrams import delay_study as st
    from armlab.errors import ArmlabInputError
    from armlab.io import atomic_write_json

    parts = PARTS if args.parts == "all" else tuple(p.strip() for p in args.parts.split(","))
    bad = [p for p in parts if p not in PARTS]
    if bad:
        raise ArmlabInputError(f"unknown study part {bad[0]!r}; choose from {', '.join(PARTS)}")
    out = Path(args.out)
    res: dict = {"seed_findings": SEED_FINDINGS}
    from armlab.controllers.feedback_linearization import DEFAULT_ALPHA, DEFAULT_BETA

    margin = st.margin_study(DEFAULT_ALPHA, DEFAULT_BETA)
    res["delay_margin"] = margin
    runs = {}

    if "sweep" in parts or "margin" in parts:
        rows = []
        for d in UNCOMPENSATED_SEED + UNCOMPENSATED_FINE:
            r, run, _ = st.run_case(d, "none")
            runs[("none", d)] = run
            rows.append(_row(r))
        res["uncompensated"] = rows
        stable = [r["delay_s"] for r in rows if r["status"] == "ok"]
        unstable = [r["delay_s"] for r in rows if r["status"] != "ok"]
        res["uncompensated_largest_stable_s"] = max(stable) if stable else None
        res["uncompensated_smallest_unstable_s"] = min(unstable) if unstable else None
        curve = st.radius_curve(DEFAULT_ALPHA, DEFAULT_BETA, max(UNCOMPENSATED_FINE))
        figs.delay_margin_plot(rows, margin, curve, out / "delay_margin.png")
        seedlike = [(f"D = {d:g} s", runs[("none", d)]) for d in (0.01, 0.02, 0.04)]
        figs.joint_paths(seedlike, out / "uncompensated_joint_paths.png",
                         "Joint paths without predictor (cf. Fig. 3.3)")
        figs.torques(seedlike + [("delay-free", runs[("none", 0.0)])],
                     out / "uncompensated_torques.png",
                     "Applied torques without predictor (cf. Fig. 3.4)")
        unst = [(f"D = {d:g} s", runs[("none", d)]) for d in unstable[:3]]
        if unst:
            figs.joint_paths(unst, out / "uncompensated_unstable_joint_paths.png",
                             "Joint paths without predictor, first unstable delays")

    if "scenarios" in parts:
        rows = []
        r, run, _ = st.run_case(0.0, "none")
        runs[("free", 0.0)] = run
        free = _row(r, scenario="delay-free")
        rows.append(free)
        for d in PREDICTOR_DELAYS:
            for p in ("rollout", "integral", "integral+resync", "none"):
                name, kw = _scheme(p, d)
                r, run, _ = st.run_case(d, name, **kw)
                runs[(p, d)] = run
                rows.append(_row(r, scenario=f"{p}, D = {d:g} s"))
        res["scenarios"] = rows
        # the issue's target: D = 1 s, exact model, vs the delay-free loop on the same path
        free_same = _late_error(runs[("free", 0.0)], 1.0 + st.SETTLE_S)
        res["target_D1"] = {
            p: {"max_abs_error_rad": _get(rows, f"{p}, D = 1 s"),
                "delay_free_max_abs_error_rad": free["max_abs_error_rad"],
                "delay_free_same_window_rad": free_same,
                "ratio": (_get(rows, f"{p}, D = 1 s") or math.inf) / free["max_abs_error_rad"],
                "target_ratio": 2.0}
            for p in ("rollout", "integral", "integral+resync")}
        for p in ("rollout", "integral"):
            group = [(f"D = {d:g} s", runs[(p, d)]) for d in PREDICTOR_DELAYS]
            figs.joint_paths(group, out / f"{p}_joint_paths.png",
                             f"Joint paths with the {p} predictor (cf. Fig. 3.5)")
            figs.torques(group, out / f"{p}_torques.png",
                         f"Applied torques with the {p} predictor (cf. Fig. 3.6)")
            for d in PREDICTOR_DELAYS:
                figs.tracking_errors(runs[(p, d)], out / f"{p}_errors_D{d:g}.png",
                                     f"Tracking errors, {p} predictor, D = {d:g} s "
                                     "(cf. Figs. 3.7-3.10)")
        figs.prediction_errors([(f"{p}, D = {d:g} s", runs[(p, d)], d)
                                for p in ("rollout", "integral", "integral+resync")
                                for d in PREDICTOR_DELAYS],
                               out / "prediction_error.png",
                               "Prediction error |P(t_k) - X(t_k + D)|")
        figs.tracking_errors(runs[("free", 0.0)], out / "delay_free_errors.png",
                             "Tracking errors, delay-free loop")

    if "robustness" in parts:
        rows = []
        d = 1.0
        for p, delays in (("none", (0.0,)), ("rollout", ROBUSTNESS_DELAYS),
                          ("integral", (1.0,)), ("integral+resync", (1.0,)),
                          ("integral+resync10", (1.0,))):
            for dd in delays:
                for label, kw in ROBUSTNESS:
                    kw = dict(kw)
                    factor = kw.pop("assumed_delay_factor", None)
                    if factor is not None:
                        if dd == 0.0:
                            continue  # the delay-free loop has no delay to mis-state
                        kw["assumed_delay"] = round(factor * dd, 10)
                    name, extra = _scheme(p, dd)
                    r, run, _ = st.run_case(dd, name, **kw, **extra)
                    if dd == d:
                        runs[("robust", p, label)] = run
                    rows.append(_row(r, scenario=f"{p}, D = {dd:g} s, {label}"))
        res["robustness"] = rows
        figs.prediction_errors([(label, runs[("robust", "rollout", label)], d)
                                for label, _ in ROBUSTNESS],
                               out / "robustness_prediction_error.png",
                               "Roll-out predictor, D = 1 s: prediction error under mismatch")
        res["mismatch_linear_analysis"] = st.mismatch_analysis(DEFAULT_ALPHA, DEFAULT_BETA, d)

    if "prediction" in parts:
        r, run, exp = st.run_case(1.0, "rollout", predictor_method="rk4")
        schemes = [("rollout", m, s) for m in ("heun2", "heun") for s in (1, 2, 4)] + \
                  [("rollout", "symplectic_euler", s) for s in (1, 4)] + \
                  [("rollout", "rk4", 1)] + \
                  [("integral", m, 1) for m in ("heun", "rk4")]
        res["prediction_error_study"] = st.prediction_error_study(run, exp, schemes, 1.0)

    if "equivalence" in parts:
        res["equivalence"] = [st.equivalence_gap(1.0, "rollout", "heun2", s)
                              for s in (1, 2, 4, 8)]

    if "integration" in parts:
        cases = [("runge_kutta5", 1e-12, None, 0.0), ("runge_kutta5", 1e-6, None, 0.0),
                 ("runge_kutta3", 1e-4, None, 0.0), ("runge_kutta3", 1e-6, None, 0.0),
                 ("runge_kutta3", 1e-8, None, 0.0), ("runge_kutta2", None, 1e-3, 0.0),
                 (None, None, None, 1e-3), (None, None, None, 2e-4)]
        res["plant_integration"] = {
            f"{p}, D = {d:g} s": st.integration_study(d, p, cases)
            for d, p in ((0.0, "none"), (1.0, "rollout"))}

    saved = _strip_wall(res)
    atomic_write_json(out / "study.json", saved)
    res["files_under"] = str(out)
    emit(args, res, _study_text(res))
    return 0


def _late_error(run, start: float):
    w = run.t >= start - 1e-9
    if not w.any():
        return None
    return float(np.abs(run.q_des[w] - run.x[w, :7]).max())


def _get(rows, scenario):
    for r in rows:
        if r.get("scenario") == scenario:
            return r["max_abs_error_rad"]
    return None


def _strip_wall(obj):
    """The JSON file without wall times, so the same study gives the same bytes."""
    if isinstance(obj, dict):
        return {k: _strip_wall(v) for k, v in obj.items()
                if not (k.endswith("wall_s") or k in ("step_ms", "realtime_factor"))}
    if isinstance(obj, list):
        return [_strip_wall(v) for v in obj]
    return obj


def _table(rows, label_key="scenario") -> list[str]:
    lines = [f"  {'case':<44} {'status':<9} {'diverged':>8} {'max|e| late':>11} "
             f"{'rms late':>9} {'peak tau S0..W2 (N m)':<44} {'wall':>6}"]
    for r in rows:
        label = r.get(label_key) or f"D = {r['delay_s']:g} s, {r['predictor']}"
        peak = ",".join(f"{x:.0f}" for x in (r["peak_torque_Nm"] or []))
        lines.append(f"  {label:<44} {r['status']:<9} "
                     f"{_fmt(r['diverged_at_s'], '.2f'):>8} {_fmt(r['max_abs_error_rad']):>11} "
                     f"{_fmt(r['rms_error_rad'], '.2e'):>9} {peak:<44} "
                     f"{r['wall_s']:>6.2f}")
    return lines


def _study_text(res: dict) -> str:
    m = res["delay_margin"]
    lines = [f"delay margin of kappa (alpha = {m['alpha']:g}, beta = {m['beta']:g} 1/s, "
             f"Ts = {m['ts_s']:g} s), linearized over the path:",
             f"  continuous-time {m['continuous_margin_s']:.4f} s; sampled (ZOH) stable up to "
             f"{m['sampled_margin_s']:.2f} s, first unstable {m['first_unstable_delay_s']:.2f} s"]
    if "uncompensated" in res:
        lines += ["uncompensated kappa (" + SEED_FINDINGS["uncompensated"] + "):",
                  f"  simulated: largest stable {res['uncompensated_largest_stable_s']} s, "
                  f"smallest unstable {res['uncompensated_smallest_unstable_s']} s"]
        lines += _table(res["uncompensated"])
    if "scenarios" in res:
        lines += ["scenarios (" + SEED_FINDINGS["predictor"] + "):"] + _table(res["scenarios"])
        for p, t in res["target_D1"].items():
            lines.append(f"  target D = 1 s, {p}: max|e| {_fmt(t['max_abs_error_rad'])} vs "
                         f"delay-free {_fmt(t['delay_free_max_abs_error_rad'])} rad "
                         f"(ratio {t['ratio']:.2f}, target <= 2)")
    if "robustness" in res:
        lines += ["robustness:"] + _table(res["robustness"])
    if "prediction_error_study" in res:
        lines.append("prediction error along the D = 1 s loop (P(t_k) vs X(t_k + D)):")
        for r in res["prediction_error_study"]:
            lines.append(f"  {r['predictor']:<8} {r['method']:<16} x{r['substeps']}: "
                         f"q {r['max_error_q_rad']:.2e} rad, qd {r['max_error_v_rad_s']:.2e} "
                         f"rad/s, {r['step_ms']:.2f} ms/step")
    if "equivalence" in res:
        lines.append("delayed loop (t >= D, perfect model) vs delay-free loop from X(D):")
        for r in res["equivalence"]:
            lines.append(f"  rollout {r['method']} x{r['substeps']}: gap q {r['gap_q_rad']:.2e} "
                         f"rad (prediction error q {r['prediction_error']['q_rad']:.2e} rad)")
    if "plant_integration" in res:
        lines.append("plant integration (deviation from the RK5 1e-12 reference):")
        for key, rows in res["plant_integration"].items():
            for r in rows:
                lines.append(f"  {key:<22} {r['integrator']:<24} acc {r['accuracy']} "
                             f"h {r['max_step_s']}: {r['max_state_deviation_from_reference_rad']:.2e}"
                             f" rad, {r['wall_s']:.2f} s")
    lines.append(f"files under {res['files_under']}")
    return "\n".join(lines)
