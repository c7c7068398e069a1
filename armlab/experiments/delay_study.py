"""``armlab delay study``: the uncompensated sweep, the predictor scenarios of Figs.
3.5-3.10, the robustness cases and the numerical studies, in one table."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

from armlab.controllers.feedback_linearization import DEFAULT_ALPHA, DEFAULT_BETA
from armlab.scoring.delay import SETTLE_S, window_error
from armlab.errors import ArmlabInputError
from armlab.experiments import delay_studies as st
from armlab.experiments.result import Result
from armlab.figures import delay as figs
from armlab.io import atomic_write_json

SEED_FINDINGS = {
    "uncompensated": "seed Figs. 3.3-3.4 (robot): D = 0.01 s tracks with larger torques; "
                     "D = 0.02 s and 0.04 s unstable",
    "predictor": "seed Figs. 3.5-3.10 (robot): D = 0.8, 0.9, 1.0 s with predictor: no torque "
                 "before t = D, torques peak at t = D, errors converge to zero after about 4 s",
}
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
#: Delays of the roll-out's robustness cases: 1 s, and shorter ones to show
#: how the sensitivity to mismatch grows with D.
ROBUSTNESS_DELAYS = (0.2, 0.5, 1.0)
PARTS = ("margin", "sweep", "scenarios", "robustness", "prediction", "equivalence",
         "integration")


@dataclass(frozen=True)
class DelayStudyConfig:
    """Which parts of the Chapter 3 study to run (the linearized delay margin always).

    Attributes:
        parts: a subset of :data:`PARTS` (default all): ``margin``, ``sweep``
            (uncompensated, D = 0 ... 0.2 s), ``scenarios`` (D = 0.8, 0.9, 1 s, Figs.
            3.5-3.10), ``robustness``, ``prediction``, ``equivalence``,
            ``integration``.

    Raises:
        ArmlabInputError: an unknown part.
    """

    parts: tuple = PARTS

    def __post_init__(self):
        bad = [p for p in self.parts if p not in PARTS]
        if bad:
            raise ArmlabInputError(f"unknown study part {bad[0]!r}; choose from "
                                   f"{', '.join(PARTS)}")


@dataclass
class DelayStudyResult(Result):
    """The study's tables and the runs behind its figures.

    Attributes:
        record: the JSON tables (delays in s, errors in rad, torques in N m, spectral
            radii, wall times in s).
        runs: the closed-loop runs behind the figures, by case.
    """

    record: dict
    runs: dict = field(default_factory=dict)


    def write(self, out: str | Path) -> None:
        """Every figure of the parts that ran and ``study.json`` (no wall times) into
        folder ``out``."""

        out, res, runs = Path(out), self.record, self.runs
        if "uncompensated" in res:
            rows = res["uncompensated"]
            curve = st.radius_curve(DEFAULT_ALPHA, DEFAULT_BETA, max(UNCOMPENSATED_FINE))
            figs.delay_margin_plot(rows, res["delay_margin"], curve, out / "delay_margin.png")
            seedlike = [(f"D = {d:g} s", runs[("none", d)]) for d in (0.01, 0.02, 0.04)]
            figs.joint_paths(seedlike, out / "uncompensated_joint_paths.png",
                             "Joint paths without predictor (cf. Fig. 3.3)")
            figs.torques(seedlike + [("delay-free", runs[("none", 0.0)])],
                         out / "uncompensated_torques.png",
                         "Applied torques without predictor (cf. Fig. 3.4)")
            unstable = [r["delay_s"] for r in rows if r["status"] == "diverged"]
            unst = [(f"D = {d:g} s", runs[("none", d)]) for d in unstable[:3]]
            if unst:
                figs.joint_paths(unst, out / "uncompensated_unstable_joint_paths.png",
                                 "Joint paths without predictor, first unstable delays")
        if "scenarios" in res:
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
        if "robustness" in res:
            figs.prediction_errors([(label, runs[("robust", "rollout", label)], 1.0)
                                    for label, _ in ROBUSTNESS],
                                   out / "robustness_prediction_error.png",
                                   "Roll-out predictor, D = 1 s: prediction error under "
                                   "mismatch")
        atomic_write_json(out / "study.json", _strip_wall(res))


def _scheme(label: str, delay: float) -> tuple[str, dict]:
    """(predictor, options) of a study label: ``integral+resync`` re-anchors once a
    window (every N steps), ``integral+resync10`` every 10 steps."""
    if label == "integral+resync":
        return "integral", {"predictor_resync": int(round(delay / 0.01))}
    if label == "integral+resync10":
        return "integral", {"predictor_resync": 10}
    return label, {}


def _row(result: dict, **extra) -> dict:
    keys = ("delay_s", "predictor", "status", "status_reason", "diverged_at_s",
            "divergence_reason", "stop_reason", "max_abs_error_rad", "rms_error_rad",
            "max_abs_error_whole_run_rad", "max_abs_error_since_arrival_rad",
            "max_abs_error_since_arrival_per_joint_rad", "settling_time_s",
            "peak_torque_Nm", "peak_torque_time_s", "max_prediction_error", "wall_s",
            "model_error", "payload_kg", "assumed_delay_s", "noise_rad")
    row = {k: result.get(k) for k in keys}
    row.update(extra)
    return row


def _get(rows, scenario, key="max_abs_error_rad"):
    for r in rows:
        if r.get("scenario") == scenario:
            return r[key]
    return None


def _strip_wall(obj):
    """The JSON file without wall times, so the same study gives the same bytes."""
    if isinstance(obj, dict):
        return {k: _strip_wall(v) for k, v in obj.items()
                if not (k.endswith("wall_s") or k in ("step_ms", "realtime_factor"))}
    if isinstance(obj, list):
        return [_strip_wall(v) for v in obj]
    return obj


def _uncompensated(res, runs):
    rows = []
    for d in UNCOMPENSATED_SEED + UNCOMPENSATED_FINE:
        r, run, _ = st.run_case(d, "none")
        runs[("none", d)] = run
        rows.append(_row(r))
    res["uncompensated"] = rows
    # stable: not stopped by a watch ("poor" runs are stable but do not track)
    stable = [r["delay_s"] for r in rows if r["status"] != "diverged"]
    unstable = [r["delay_s"] for r in rows if r["status"] == "diverged"]
    res["uncompensated_largest_stable_s"] = max(stable) if stable else None
    res["uncompensated_smallest_unstable_s"] = min(unstable) if unstable else None


def _scenarios(res, runs):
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
    res["target_D1"] = {p: _target(rows, runs, p) for p in
                        ("rollout", "integral", "integral+resync")}


def _target(rows, runs, p: str, delay: float = 1.0) -> dict:
    """The target: D = 1 s, exact model, against the delay-free loop on the same
    path over the SAME window [D + 3 s, end] (``ratio``), and the whole runs after the
    first torque arrival beside it (delayed loop over [D, end], delay-free over
    [0, end])."""
    free = runs[("free", 0.0)]
    same = window_error(free, delay + SETTLE_S)
    tail = _get(rows, f"{p}, D = {delay:g} s")
    return {"max_abs_error_rad": tail, "error_window_s": [delay + SETTLE_S, float(free.t[-1])],
            "delay_free_same_window_rad": same,
            "ratio": (tail if tail is not None else math.inf) / same,
            "max_abs_error_since_arrival_rad": _get(rows, f"{p}, D = {delay:g} s",
                                                    "max_abs_error_since_arrival_rad"),
            "delay_free_since_arrival_rad": _get(rows, "delay-free",
                                                 "max_abs_error_since_arrival_rad"),
            "target_ratio": 2.0}


def _robustness(res, runs):
    rows = []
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
                if dd == 1.0:
                    runs[("robust", p, label)] = run
                rows.append(_row(r, scenario=f"{p}, D = {dd:g} s, {label}"))
    res["robustness"] = rows
    res["mismatch_linear_analysis"] = st.mismatch_analysis(DEFAULT_ALPHA, DEFAULT_BETA, 1.0)


def run_delay_study(config: DelayStudyConfig = DelayStudyConfig()) -> DelayStudyResult:
    """Run the parts of ``config`` (the linearized delay margin always): the loop
    (3.7) with kappa (3.72), uncompensated or with the roll-out or the integral
    predictor (3.8)-(3.9)."""
    parts = config.parts
    res: dict = {"seed_findings": SEED_FINDINGS,
                 "delay_margin": st.margin_study(DEFAULT_ALPHA, DEFAULT_BETA)}
    runs: dict = {}
    if "sweep" in parts or "margin" in parts:
        _uncompensated(res, runs)
    if "scenarios" in parts:
        _scenarios(res, runs)
    if "robustness" in parts:
        _robustness(res, runs)
    if "prediction" in parts:
        _, run, built = st.run_case(1.0, "rollout", predictor_method="rk4")
        schemes = [("rollout", m, s) for m in ("heun2", "heun") for s in (1, 2, 4)] + \
                  [("rollout", "symplectic_euler", s) for s in (1, 4)] + \
                  [("rollout", "rk4", 1)] + \
                  [("integral", m, 1) for m in ("heun", "rk4")]
        res["prediction_error_study"] = st.prediction_error_study(run, built, schemes, 1.0)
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
    return DelayStudyResult(res, runs)
