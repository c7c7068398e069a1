"""``armlab bench sweep``: Dask scaling of a 16-scenario delay sweep, 1 vs 2 workers.

Runs the same sweep on a local Dask cluster with one worker and with two (one thread
each, separate processes), checks that the stored results are byte-identical, and
reports the speed-up. Needs two free cores to show it.
"""

from __future__ import annotations

from armlab.benchmarks import Option

NAME = "sweep"
HELP = "16-scenario delay sweep on Dask with 1 and 2 workers: wall times, speed-up, same bytes"

#: Stable cases of similar cost (the scenarios of the predictor study at more delays):
#: a sweep of runs that diverge after a few tenths of a second would measure Dask's
#: per-task overhead, not the sweep.
SPEC = {
    "name": "bench-delay-16",
    "kind": "delay",
    "grid": {"delay": [0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0],
             "predictor": ["rollout", "integral"]},
}


OPTIONS = (
    Option("--keep", None, "str", "keep the two result folders under DIR", metavar="DIR"),
)


def _warm_up():
    from armlab.batch.runner import run_scenario

    for predictor in ("rollout", "integral"):
        run_scenario({"kind": "delay", "seed": 0,
                      "params": {"delay": 0.02, "duration": 0.05, "predictor": predictor}})


def _files(root):
    return {p.relative_to(root).as_posix(): p.read_bytes()
            for p in sorted(root.rglob("*")) if p.is_file() and "timing" not in p.parts}


def run(keep: str | None = None) -> dict:
    import tempfile
    import time
    from pathlib import Path

    from distributed import LocalCluster

    from armlab.batch.runner import run_sweep
    from armlab.batch.spec import sweep_from_dict

    sweep = sweep_from_dict(SPEC)
    root = Path(keep) if keep else Path(tempfile.mkdtemp(prefix="armlab-bench-"))
    wall = {}
    for n in (1, 2):
        out = root / f"workers{n}"
        with LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                          dashboard_address=None) as cluster:
            # warm every worker up (imports, compiled kernels) so the timing is the sweep's
            from distributed import Client

            with Client(cluster) as client:
                client.run(_warm_up)
            start = time.perf_counter()
            run_sweep(sweep, out, scheduler=cluster.scheduler_address, progress=False)
            wall[n] = time.perf_counter() - start
    same = _files(root / "workers1") == _files(root / "workers2")
    return {"scenarios": len(sweep.scenarios), "wall_1_worker_s": wall[1],
            "wall_2_workers_s": wall[2], "speedup": wall[1] / wall[2],
            "target_speedup": 1.7, "identical_results": same}
