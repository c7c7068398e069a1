"""Genetic algorithm over the normalized B_n (2.25), with DEAP: one population or islands.

The seed's settings (Sec. 2.4.2, MATLAB ``ga``): population 200, 400 generations,
migration fraction 0.2 every 20 generations, TolFun = TolCon = 1e-6. Where the seed
is silent the operators follow MATLAB ga's defaults in DEAP's terms:

* elitism: the best 5 % of a population survive unchanged (MATLAB EliteCount);
* selection: tournaments of 2;
* crossover with probability 0.8 (MATLAB CrossoverFraction): simulated binary,
  bounded (eta = 15);
* mutation: polynomial, bounded (eta = 20, each gene with probability 1/7), keeping
  every child within (2.15)-(2.16) (MATLAB's "adaptfeasible" also stays feasible);
* stopping: 400 generations, or when the best value improved by less than TolFun
  (relative) over 50 generations (MATLAB's MaxStallGenerations with TolFun).

Islands ("ga-islands"): 4 sub-populations of 50 that evolve apart; every 20
generations each sends its best 20 % (10) to the next island on a ring, replacing
that island's worst (DEAP ``migRing``). The seed's MATLAB run names a migration
fraction and interval, which act only with sub-populations; it does not say how many.

Every random choice comes from ``random.Random(seed)`` in the main process; workers
only evaluate (the batch entry point, bit-for-bit independent of how a population
is split), so the result depends on the seed alone, not on the number of workers.
A cost whose measurements are noisy (``keyed_batches``, the executed motion) is told
each individual's evaluation number, the GA's running count, so its noise is fixed by
the GA's bookkeeping and not by the worker that runs it.
"""

from __future__ import annotations

import copy
import multiprocessing as mp
import random
import time

import numpy as np
from deap import base, tools

from armlab.optimization.trajectory import B_MAX, B_MIN, denormalize, normalize

ELITE_FRACTION = 0.05
CX_PROB = 0.8
ETA_CX = 15.0
ETA_MUT = 20.0
STALL_GENERATIONS = 50
TOL_FUN = 1e-6
ISLANDS = 4
MIGRATION_FRACTION = 0.2
MIGRATION_INTERVAL = 20

_WORKER_COST = None  # set in the parent before forking the pool


class _Fitness(base.Fitness):
    weights = (-1.0,)


class Individual(list):
    """A B_n vector with a DEAP fitness."""

    def __init__(self, values):
        super().__init__(values)
        self.fitness = _Fitness()


def _energies(cost, rows, first: int):
    """Energies of ``rows`` (B_n), the first being evaluation number ``first``."""
    B = denormalize(np.asarray(rows))
    if getattr(cost, "keyed_batches", False):
        return cost.energy_batch(B, first=first)
    return cost.energy_batch(B)


def _evaluate_chunk(job):
    rows, first = job
    return _energies(_WORKER_COST, rows, first)


class _Evaluator:
    """Energies of a list of individuals, in one process or over a fork pool."""

    def __init__(self, cost, workers: int):
        global _WORKER_COST
        self.cost = cost
        self.workers = workers
        self.count = 0
        self.pool = None
        if workers > 1:
            _WORKER_COST = cost
            self.pool = mp.get_context("fork").Pool(workers)

    def __call__(self, individuals):
        todo = [ind for ind in individuals if not ind.fitness.valid]
        if not todo:
            return
        rows = np.array(todo, dtype=float)
        if self.pool is None:
            values = _energies(self.cost, rows, self.count)
        else:
            parts = [p for p in np.array_split(np.arange(len(rows)), self.workers) if p.size]
            jobs = [(rows[p], self.count + int(p[0])) for p in parts]
            values = np.concatenate(self.pool.map(_evaluate_chunk, jobs))
        for ind, v in zip(todo, values):
            ind.fitness.values = (float(v),)
        self.count += len(todo)

    def close(self):
        if self.pool is not None:
            self.pool.terminate()
            self.pool.join()
            self.pool = None


def _toolbox(rng: random.Random):
    lo, hi = normalize(B_MIN).tolist(), normalize(B_MAX).tolist()
    tb = base.Toolbox()
    # DEAP's operators draw from the module ``random``: we seed it and also keep our
    # own generator for initialization, so one seed fixes everything.
    tb.register("mate", tools.cxSimulatedBinaryBounded, eta=ETA_CX, low=lo, up=hi)
    tb.register("mutate", tools.mutPolynomialBounded, eta=ETA_MUT, low=lo, up=hi,
                indpb=1.0 / 7.0)
    tb.register("select", tools.selTournament, tournsize=2)
    tb.lo, tb.hi = lo, hi
    return tb


def _new_population(rng: random.Random, size: int, lo, hi):
    return [Individual([rng.uniform(l_, h_) for l_, h_ in zip(lo, hi)]) for _ in range(size)]


def _generation(pop, tb, evaluate):
    n_elite = max(1, int(round(ELITE_FRACTION * len(pop))))
    elite = [tb.clone(ind) for ind in tools.selBest(pop, n_elite)]
    offspring = [tb.clone(ind) for ind in tb.select(pop, len(pop) - n_elite)]
    for a, b in zip(offspring[::2], offspring[1::2]):
        if random.random() < CX_PROB:
            tb.mate(a, b)
            del a.fitness.values, b.fitness.values
    for ind in offspring:
        before = list(ind)
        tb.mutate(ind)
        if list(ind) != before:
            del ind.fitness.values
    evaluate(offspring)
    pop[:] = elite + offspring


def run_ga_core(cost, seed: int = 0, population: int = 200, generations: int = 400,
                islands: int = 1, workers: int = 1, progress=None,
                tol_fun: float = TOL_FUN) -> dict:
    """Minimize E over B within (2.15)-(2.16); returns the best B and the history."""
    random.seed(seed)
    rng = random.Random(seed)
    tb = _toolbox(rng)
    tb.register("clone", copy.deepcopy)
    evaluate = _Evaluator(cost, workers)
    sizes = [population // islands + (1 if i < population % islands else 0)
             for i in range(islands)]
    start = time.perf_counter()
    try:
        pops = [_new_population(rng, s, tb.lo, tb.hi) for s in sizes]
        for p in pops:
            evaluate(p)
        best_hist, mean_hist, best_B_hist = [], [], []
        stop_reason = "generations"
        gen = 0
        for gen in range(1, generations + 1):
            for p in pops:
                _generation(p, tb, evaluate)
            if islands > 1 and gen % MIGRATION_INTERVAL == 0:
                k = max(1, int(round(MIGRATION_FRACTION * min(sizes))))
                tools.migRing(pops, k, tools.selBest, replacement=tools.selWorst)
            everyone = [ind for p in pops for ind in p]
            best = tools.selBest(everyone, 1)[0]
            best_hist.append(best.fitness.values[0])
            mean_hist.append(float(np.mean([ind.fitness.values[0] for ind in everyone])))
            best_B_hist.append(list(best))
            if progress is not None:
                progress(gen)
            if tol_fun > 0 and gen > STALL_GENERATIONS:
                old = best_hist[-1 - STALL_GENERATIONS]
                if (old - best_hist[-1]) <= tol_fun * abs(old):
                    stop_reason = f"stall: best improved < TolFun over {STALL_GENERATIONS} gen."
                    break
    finally:
        evaluate.close()
    wall = time.perf_counter() - start
    return {"B": denormalize(np.array(best_B_hist[-1])), "energy_J": best_hist[-1],
            "generations": gen, "evaluations": evaluate.count, "wall_s": wall,
            "stopped_by": stop_reason, "best_history": np.array(best_hist),
            "mean_history": np.array(mean_hist), "best_B_history": np.array(best_B_hist),
            "islands": islands, "population": population, "workers": workers}


def settings(islands: int, tol_fun: float) -> dict:
    """The operator settings of a run, as reported with its result."""
    return {"elite_fraction": ELITE_FRACTION, "crossover_probability": CX_PROB,
            "eta_crossover": ETA_CX, "eta_mutation": ETA_MUT,
            "stall_generations": STALL_GENERATIONS, "tol_fun": tol_fun,
            "migration_fraction": MIGRATION_FRACTION if islands > 1 else None,
            "migration_interval": MIGRATION_INTERVAL if islands > 1 else None}
