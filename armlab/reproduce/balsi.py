"""Report step: BaLSI adaptive control of the two-link arm (Chapter 4, Sec. 4.3-4.4)."""

from __future__ import annotations

from armlab.diagrams.balsi_cases import SEED_THETA0, lumped_from_seed
from armlab.figures.balsi import comparison_figures, run_figures
from armlab.experiments.balsi import BalsiConfig, run_balsi
from armlab.models.two_link import lumped_parameters, make_two_link_plant
from armlab.reproduce import Row, StepResult
from armlab.verification.seed_regressor import residuals

ORDER = 40
TITLE = "BaLSI adaptive control, two-link arm (Chapter 4)"
#: wall seconds (--fast, full) on the project's 2-core machine, each measured in one
#: run of the whole job (load ~2, Numba's kernels cached; a first run compiles them)
ESTIMATE_S = (1.9, 2.1)

_SEED_SAYS = {
    ("regulation", "none"): "completely unstable (Figs. 4.2-4.3)",
    ("tracking", "none"): "unstable (Sec. 4.4.1)",
    ("regulation", "balsi"): "first trigger 1.44 s, then every T = 5 s; converges",
    ("tracking", "balsi"): "first trigger 4.12 s, then every T = 5 s; tracks",
    ("regulation", "slotine-li"): "not shown",
    ("tracking", "slotine-li"): "not shown",
}


def _ours(s: dict) -> str:
    trig = ", ".join(f"{t:.3g}" for t in s["trigger_times_s"][:3])
    parts = [f"{s['status']}", f"final |E| {s['final_error_norm']:.2g}"]
    if s["identifier"] == "balsi":
        parts.insert(1, f"triggers {trig or 'none'} s; {s['switches']} switch(es)")
        parts.append(f"theta_hat {[round(x, 4) for x in s['theta_hat_final']]}")
    settle = s.get("settle_time_s")
    parts.append("settles at %.3g s" % settle if settle is not None else "never settles")
    return "; ".join(parts)


def _note(case: str, ident: str, s: dict) -> str:
    if ident == "none":
        return ("gravity is known here and only inertial terms are wrong, so the arm swings "
                "on without converging instead of blowing up")
    if ident == "balsi":
        return ("the trigger times depend on alpha, beta, which the seed does not state "
                "(alpha = beta = 1 here, not tuned); the exact law identifies theta at the "
                "first event, hence one switch")
    return "the seed argues for BaLSI against classical adaptation but shows no baseline"


def run(out_dir, fast: bool) -> StepResult:

    duration = 10.0 if fast else 20.0
    rows, figures, data = [], [], {}
    for name in ("regulation", "tracking"):
        result = run_balsi(BalsiConfig(name, ("balsi", "none", "slotine-li"),
                                       duration=duration))
        runs = result.runs
        for ident, r in runs.items():
            s = {k: v for k, v in r.summary.items()
                 if k not in ("wall_s", "realtime_factor", "build_s", "update_ms")}
            data[f"{name}/{ident}"] = s
            rows.append(Row(f"{name}, identifier {ident}", _SEED_SAYS[(name, ident)], _ours(s),
                            f"armlab balsi run --case {name} --identifier {ident} "
                            f"--duration {duration:g}", _note(name, ident, s)))
        figures += [p.name for p in run_figures(runs["balsi"], out_dir, f"balsi_{name}_balsi")]
        figures += [p.name for p in comparison_figures(runs, out_dir, f"balsi_{name}_all")]
    lumped = lumped_parameters(make_two_link_plant())
    res = residuals(lumped.theta, lumped.gravity, samples=200 if fast else 500, seed=0,
                    a_inside=lumped_from_seed(SEED_THETA0))
    rows.append(Row("Parametrization (4.47)-(4.50)", "xdot = f + g theta, linear in theta",
                    f"not exact: residual {res['with_gravity']:.3g} rad/s^2 with gravity, "
                    f"{res['without_gravity_den_at_other']:.3g} with den at theta_hat_0",
                    "armlab balsi seed-regressor",
                    "(4.48)-(4.49) omit gravity and divide by den(theta); BaLSI here uses the "
                    "exactly linear momentum form"))
    data["seed_regressor"] = res
    return StepResult(TITLE, rows, figures, data=data)
