"""Run a sweep through a ``concurrent.futures`` executor: local processes or Dask.

``workers=1`` runs in this process; ``workers=N`` uses a spawn-based process pool (each
worker builds its own Drake objects); ``scheduler=ADDRESS`` submits to a running
``dask.distributed`` scheduler through ``Client.get_executor()``, the same interface.
Results never depend on the executor: each scenario carries its own seed.
"""

from __future__ import annotations

import multiprocessing
import os
import time
from contextlib import contextmanager
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path

from armlab.batch.kinds import check_params, get_kind
from armlab.batch.spec import Sweep
from armlab.batch.store import ResultStore
from armlab.errors import ArmlabInputError


def run_scenario(scenario: dict) -> dict:
    """Run one scenario (a plain dict, so it pickles anywhere): result and timing apart."""
    kind = get_kind(scenario["kind"])
    params = check_params(kind.name, scenario["params"])
    start = time.perf_counter()
    try:
        result = dict(kind.function()(params, scenario["seed"]))
    except ArmlabInputError as exc:
        result = {"status": "error", "error": str(exc)}
    timing = {"wall_s": time.perf_counter() - start}
    for key in kind.timing_keys:
        if key in result:
            timing[f"result.{key}"] = result.pop(key)
    return {"result": result, "timing": timing}


def _inline_results(todo):
    """workers = 1: run in this process, one at a time, yielding as each finishes."""
    for scenario in todo:
        yield scenario, run_scenario(scenario.as_dict())


def _pooled_results(executor, todo):
    futures = {executor.submit(run_scenario, s.as_dict()): s for s in todo}
    for future in as_completed(futures):
        yield futures[future], future.result()


def make_executor(workers: int = 1, scheduler: str | None = None):
    """(executor, closer) for local workers or a Dask scheduler address.

    The executor is None for ``workers == 1``: scenarios then run in this process, one
    after the other, each stored as soon as it finishes.
    """
    if scheduler is not None:
        try:
            from distributed import Client

            client = Client(scheduler, timeout="5s")
        except (OSError, TimeoutError, ValueError) as exc:
            raise ArmlabInputError(
                f"cannot reach Dask scheduler at {scheduler!r}: {type(exc).__name__}") from None
        return client.get_executor(), client.close
    if workers == 1:
        return None, lambda: None
    pool = ProcessPoolExecutor(max_workers=workers,
                               mp_context=multiprocessing.get_context("spawn"))
    return pool, lambda: pool.shutdown(wait=True, cancel_futures=True)


@dataclass
class SweepReport:
    total: int
    skipped: int
    ran: int
    errors: int
    wall_s: float
    reused: int = 0

    def as_dict(self) -> dict:
        return {"scenarios": self.total, "skipped_completed": self.skipped, "ran": self.ran,
                "errors": self.errors, "wall_s": self.wall_s,
                "reused_from_other_sweeps": self.reused}


def sweep_folders(parent) -> list:
    """The sweep folders already under ``parent`` (what a new sweep there may copy a
    scenario from instead of running it again, ``run_sweep(reuse=...)``)."""
    parent = Path(parent)
    return sorted(p for p in parent.iterdir() if (p / "sweep.json").is_file()) \
        if parent.is_dir() else []


def _reuse(store: ResultStore, todo: list, folders) -> list:
    """The scenarios of ``todo`` that no sweep under ``folders`` has stored; those it
    has are copied into ``store`` (a scenario's result is a function of its kind,
    params and seed alone, so a copy is the run)."""
    others = [ResultStore(f) for f in folders if Path(f).resolve() != store.root.resolve()]
    left = []
    for s in todo:
        if not any(store.copy_from(o, s) for o in others):
            left.append(s)
    return left


@contextmanager
def shared_pool(workers: int):
    """One local process pool for several sweeps in a row (None for one worker): its
    workers start, and import armlab and Drake (~3 s each), once instead of once a
    sweep. Shut down on leaving, pending scenarios cancelled."""
    executor, close = make_executor(workers)
    try:
        yield executor
    finally:
        close()


@contextmanager
def one_thread_blas_process():
    """A pool of one spawned process whose BLAS runs on one thread, for a dense
    linear-algebra part run in order (its results then do not depend on how many
    threads the machine's load leaves OpenBLAS: the 749 x 749 eigensolve of the seed
    loop's spectral radius took 11.3 s on two threads of the shared 2-core machine
    under a load of 2, 0.31 s on one). OpenBLAS reads its thread count when a process
    loads it, so the worker is started while the variable says one."""
    old = os.environ.get("OPENBLAS_NUM_THREADS")
    os.environ["OPENBLAS_NUM_THREADS"] = "1"
    pool = ProcessPoolExecutor(max_workers=1, mp_context=multiprocessing.get_context("spawn"))
    try:
        pool.submit(int).result()  # the worker starts now, with the variable set
    finally:
        if old is None:
            del os.environ["OPENBLAS_NUM_THREADS"]
        else:
            os.environ["OPENBLAS_NUM_THREADS"] = old
    try:
        yield pool
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def run_sweep(sweep: Sweep, out_dir, workers: int = 1, scheduler: str | None = None,
              progress: bool = True, reuse=(), executor=None) -> SweepReport:
    """Run every scenario not yet stored under ``out_dir`` (nor under one of the sweep
    folders ``reuse``, from which it is copied); write the merged table. ``executor``:
    a running one to submit to (:func:`shared_pool`; left running), in place of
    ``workers`` / ``scheduler``."""
    store = ResultStore(out_dir)
    todo = [s for s in sweep.scenarios if not store.done(s)]
    skipped = len(sweep.scenarios) - len(todo)
    todo = _reuse(store, todo, reuse)
    start = time.perf_counter()
    if executor is None:
        executor, close = make_executor(workers, scheduler)
    else:
        close = lambda: None  # noqa: E731 - the caller's pool outlives the sweep
    store.write_index(sweep)
    errors = 0
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(sweep.scenarios), initial=len(sweep.scenarios) - len(todo),
                   desc=sweep.name, unit="scenario", leave=False)
    try:
        results = _inline_results(todo) if executor is None else _pooled_results(executor, todo)
        for scenario, out in results:
            store.save(scenario, out["result"], out["timing"])
            errors += out["result"].get("status") == "error"
            if bar is not None:
                bar.update(1)
    finally:
        if bar is not None:
            bar.close()
        close()
    store.write_table(sweep)
    return SweepReport(len(sweep.scenarios), skipped, len(todo), errors,
                       time.perf_counter() - start,
                       len(sweep.scenarios) - skipped - len(todo))
