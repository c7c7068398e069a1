"""Report step: robustness maps from the shipped sweeps."""

from __future__ import annotations

from armlab.batch.maps import accuracy_map, es_tuning_map, ga_seed_plot, stability_map
from armlab.batch.runner import shared_pool
from armlab.batch.store import ResultStore
from armlab.reproduce import Row, StepResult, run_step_sweep

ORDER = 50
TITLE = "Robustness maps and sweeps (beyond the seed)"
#: wall seconds (--fast, full) on the project's 2-core machine, each measured in one
#: run of the whole job (load ~2, Numba's kernels cached; a first run compiles them)
ESTIMATE_S = (9.4, 33.9)


def run(out_dir, fast: bool) -> StepResult:
    # one pool of 2 workers for the step's sweeps (a pool's start costs ~3 s)
    with shared_pool(2) as pool:
        return _run_step(out_dir, fast, pool)


def _run_step(out_dir, fast: bool, pool) -> StepResult:
    suffix = "-fast" if fast else ""
    rows, figures, data = [], [], {}
    plans = (("delay-stability", stability_map), ("predictor-accuracy", accuracy_map),
             ("ga-seeds", ga_seed_plot), ("es-tuning", es_tuning_map))
    for name, plot in plans:
        sweep, folder, report = run_step_sweep(name + suffix, out_dir, pool)
        store = ResultStore(folder)
        fig = plot(store, sweep, out_dir / f"{name}.png")
        figures.append(fig.name)
        results = [store.load(s)["result"] for s in sweep.scenarios]
        data[name] = {"scenarios": report.total, "errors": report.errors}
        cmd = f"armlab sweep {name}{suffix} --workers 2"
        if name == "delay-stability":
            for pred in ("none", "rollout"):
                sel = [(s, r) for s, r in zip(sweep.scenarios, results)
                       if s.params["predictor"] == pred]
                ok = [s for s, r in sel if r["status"] != "diverged"]
                poor = sum(1 for _, r in sel if r["status"] == "poor")
                exact_ok = [s.params["delay"] for s in ok if s.params["model_error"] == 0.0]
                rows.append(Row(f"stable cases, predictor {pred}", "ISS: robust to small errors",
                                f"{len(ok)} of {len(sel)} stable ({poor} of them poor: tail "
                                f"max |e| above 0.1 rad); exact model stable up to "
                                f"D = {max(exact_ok) if exact_ok else 0:g} s", cmd,
                                "noise 1e-4 rad; see the map for which (D, error) fail"))
        elif name == "predictor-accuracy":
            best = {}
            for s, r in zip(sweep.scenarios, results):
                e = (r.get("max_prediction_error") or {}).get("q_rad")
                if e is not None and s.params["delay"] == 1.0:
                    best[(s.params["predictor"], s.params["period"])] = e
            text = ", ".join(f"{p} Ts={ts:g}: {e:.1e}" for (p, ts), e in sorted(best.items()))
            rows.append(Row("prediction error at D = 1 s (rad)", "-", text, cmd,
                            "exact model; error grows with Ts (coarser roll-out)"))
        elif name == "es-tuning":
            ok = [(s, r) for s, r in zip(sweep.scenarios, results) if "energy_J" in r]
            best = min(r["energy_J"] for _, r in ok)
            near = [s for s, r in ok if r["energy_J"] - best < 1e-3]
            rows.append(Row("ES tuning (kappa, a)", "tuning not stated",
                            f"{len(near)} of {len(ok)} tunings end within 1 mJ of the best "
                            f"({best:.4f} J)", cmd,
                            "the map shows the iterations and the gap for each tuning"))
        else:
            energies = [r["energy_J"] for r in results if "energy_J" in r]
            rows.append(Row("GA optimum over seeds", "36.631 J (one run)",
                            f"{min(energies):.3f} to {max(energies):.3f} J over "
                            f"{len(energies)} runs", cmd,
                            "the GA finds the same optimum from every seed" if
                            max(energies) - min(energies) < 0.05 else "the GA's result "
                            "depends on its seed"))
    return StepResult(TITLE, rows, figures, data=data)
