"""Report step: energy-optimal S-curve motions (Chapter 2, Sec. 2.3-2.6)."""

from __future__ import annotations

from armlab.batch.runner import one_thread_blas_process
from armlab.figures.arm_poses import write_fig_2_13
from armlab.experiments.energy_nominal import NominalConfig, run_nominal
from armlab.experiments.energy_optimize import OptimizeConfig, run_optimize
from armlab.experiments.energy_sensitivity import (
    SensitivityConfig,
    run_energy_sensitivity,
)
from armlab.experiments.energy_setup import EnergySetup
from armlab.experiments.energy_time import TimeEnergyConfig, run_time_energy
from armlab.models.options import ModelOptions
from armlab.reproduce import Row, StepResult, command_text

ORDER = 20
TITLE = "Energy-optimal S-curve motions (Chapter 2, Sec. 2.3-2.6)"
#: wall seconds (--fast, full) on the project's 2-core machine, each measured in one
#: run of the whole job (load ~2, Numba's kernels cached; a first run compiles them)
ESTIMATE_S = (15.3, 32.7)

SEED = {
    "nominal": "E = 45.34 J",
    "es": "36.527 J, 19.44 %, 137 s",
    "ga": "36.631 J, 19.21 %, 46 400 evaluations, 2876 s",
    "ga-islands": "(GA with migration: as above)",
    "nlp": "- (not in the seed)",
}
WHY = {
    "nominal": "our S1 spring constants are our own choice (the seed publishes none), and "
               "the spring carries most of the energy",
    "es": "same pattern of B at the optimum (S0, S1, E1 at B_min, E0, W0 at B_max); the "
          "saving depends on the spring, which is ours; ES in ln B with period averaging "
          "and a gain from the averaged-loop limit converges in ~320 iterations",
    "ga": "our energy evaluation is compiled and batched (0.6 ms), the seed's GA spent about "
          "62 ms per evaluation",
    "ga-islands": "4 ring islands of 50, migration 0.2 every 20 generations",
    "nlp": "the reference optimum ES and GA are judged against (SNOPT, exact gradients)",
}


_walls: dict = {}


def _setup(spring: bool) -> EnergySetup:
    return EnergySetup(options=ModelOptions() if spring else ModelOptions(spring=None))


def _opt_row(method: str, spring: bool, out_dir, fast: bool):
    folder = out_dir / ("spring_on" if spring else "spring_off")
    argv = ["energy", "optimize", "--method", method, "--seed", "0", "--out", str(folder)]
    settings = {}
    if method.startswith("ga"):
        argv += ["--workers", "2"]
        settings["workers"] = 2
        if fast:
            argv += ["--generations", "100"]
            settings["generations"] = 100
    if not spring:
        argv.append("--no-spring")
    result = run_optimize(OptimizeConfig(method, _setup(spring), 0, **settings))
    result.write(folder)
    if method == "nlp" and spring:
        # the arm itself: Fig. 2.13 and a replay page of the optimal vs nominal motion
        write_fig_2_13(out_dir / "fig_2_13.png", result.B)
        result.write_replay(out_dir / "replay_optimal_vs_nominal.html")
    r = result.to_json()
    _walls[method, spring] = r["wall_s"]
    ours = (f"{r['energy_J']:.4f} J, {r['saving_pct']:.2f} %, {r['evaluations']} evaluations, "
            f"{r['wall_s']:.2f} s")
    label = f"{method} optimum, spring {'on' if spring else 'off'}"
    return Row(label, SEED[method] if spring else "-", ours, command_text(argv),
               WHY[method]), r


def _time_energy(out_dir) -> dict:
    """Table 2.9's trade-off, written into ``out_dir``; its record."""
    timed = run_time_energy(TimeEnergyConfig(5.0))
    timed.write(out_dir)
    return timed.to_json()


def run(out_dir, fast: bool) -> StepResult:
    # the time-energy trade-off (single-threaded SNOPT solves, ~7 s) runs in a process
    # of its own beside the rest of the step
    with one_thread_blas_process() as pool:
        timed = pool.submit(_time_energy, out_dir)
        return _run_step(out_dir, fast, timed)


def _run_step(out_dir, fast: bool, timed) -> StepResult:
    rows, data = [], {}
    for spring in (True, False):
        argv = ["energy", "nominal"] + ([] if spring else ["--no-spring"])
        r = run_nominal(NominalConfig(_setup(spring))).to_json()
        data[f"nominal_spring_{spring}"] = r
        rows.append(Row(f"nominal energy (2.20), spring {'on' if spring else 'off'}",
                        SEED["nominal"] if spring else "-",
                        f"{r['energy_J']:.3f} J; S1 share "
                        f"{100 * r['per_joint_J']['S1'] / r['energy_J']:.0f} %",
                        command_text(argv), WHY["nominal"]))
    methods = ("es", "ga", "ga-islands", "nlp")
    for spring in (True, False):
        for method in methods:
            if fast and not spring and method.startswith("ga"):
                continue
            row, r = _opt_row(method, spring, out_dir, fast)
            rows.append(row)
            data[f"{method}_spring_{spring}"] = {k: v for k, v in r.items() if k != "wall_s"}
    es, ga = data.get("es_spring_True"), data.get("ga_spring_True")
    if es and ga:
        # data holds results only; the wall times were noted as each command ran
        ratio = _walls["ga", True] / _walls["es", True]
        rows.append(Row("GA / ES wall-time ratio", "2876 s / 137 s = 21",
                        f"{ratio:.1f} ({_walls['ga', True]:.1f} s / {_walls['es', True]:.2f} s)",
                        "(the es and ga rows above; also armlab bench es --ga)",
                        "GA with the seed's settings and stall rule, "
                        "2 workers" + (", 100 generations (--fast)" if fast else "")))
    samples = 256 if fast else 1024
    argv = ["energy", "sensitivity", "--method", "sobol", "--samples", str(samples),
            "--out", str(out_dir)]
    sens = run_energy_sensitivity(SensitivityConfig("sobol", samples, 0))
    sens.write(out_dir)
    s = sens.to_json()
    rows.append(Row("global sensitivity (Figs. 2.5-2.6)", "B dominates C",
                    f"B dominates C: {s['B_dominates_C']} (every joint: "
                    f"{s['B_dominates_C_every_joint']})", command_text(argv),
                    "the verdict depends on the C range [2.5, 3.5], our choice; the seed "
                    "gives none"))
    data["sensitivity"] = {k: v for k, v in s.items() if k != "wall_s"}
    argv = ["energy", "time-energy", "--gamma", "5", "--out", str(out_dir)]
    te = timed.result()
    fit = te["models"]["fit"]
    rows.append(Row("time-energy, gamma = 5 (Table 2.9)",
                    "cost 76.81 -> 65.97, t_f 8 -> 4.9087 s, E 41.43 J",
                    f"nominal {fit['nominal_tf_8s']['time_energy']:.2f}; SNOPT "
                    f"{fit['nlp']['time_energy']:.2f} at t_f {fit['nlp']['t_f_s']:.3f} s, "
                    f"E {fit['nlp']['energy_J']:.2f} J; ES {fit['es']['time_energy']:.2f} "
                    f"({fit['es_stopped_by']})", command_text(argv),
                    "outside the seed's range its fitted t_f(min B) (2.64) rewards ever "
                    "faster motion; the seed's nominal 76.81 uses E = 36.81 J, not 45.34 J"))
    data["time_energy"] = te
    rows.append(Row("the arm at t = 1, 3, 5, 6 s, nominal vs optimal (Fig. 2.13)",
                    "poses drawn from the robot", "energy/fig_2_13.png (and the replay page "
                    "energy/replay_optimal_vs_nominal.html)",
                    "armlab energy optimize --method nlp --html "
                    "energy/replay_optimal_vs_nominal.html",
                    "the SNOPT optimum (spring on) drawn on the URDF's visual geometry, the "
                    "nominal motion as a grey shadow; the replay opens offline"))
    figures = [f"spring_on/optimize_{m}_{kind}.png"
               for m, kind in (("es", "B"), ("es", "energy"), ("ga", "energy"), ("nlp", "paths"),
                               ("nlp", "torques"))]
    figures += ["sensitivity_sobol_indices.png", "time_energy_fit_cost.png",
                "fig_2_13.png"]
    figures = [f for f in figures if (out_dir / f).exists()]
    return StepResult(TITLE, rows, figures, data=data)
