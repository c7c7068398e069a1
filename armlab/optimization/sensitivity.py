"""Global sensitivity of E over the 14 B_i, C_i (Sec. 2.4.2, Figs. 2.5-2.6), with SALib.

Bounds: B_i within (2.15)-(2.16); C_i within [2.5, 3.5] by default. The seed states
no bounds for C: C > 2 is needed for a zero initial acceleration (qdd ~ t^(C-2)),
and [2.5, 3.5] is +-17 % around the fitted 2.93-2.99 of Table 2.6. Note that the
answer to "does B dominate C?" depends on these ranges: B spans a factor of 20,
while C in [2.5, 3.5] changes t^C at t = 8 s by a factor 8 (t^C = exp(C ln t)).

Sobol (Saltelli sampling, first-order and total indices, no second order) and Morris
(elementary effects, mu*, sigma), both with bootstrap confidence intervals at 95 %.
Every draw is seeded.
"""

from __future__ import annotations

import time

import numpy as np

from armlab.errors import ArmlabInputError
from armlab.optimization.trajectory import B_MAX, B_MIN, JOINT_LABELS

DEFAULT_C_RANGE = (2.5, 3.5)
METHODS = ("sobol", "morris")


def problem(c_range=DEFAULT_C_RANGE) -> dict:
    lo, hi = float(c_range[0]), float(c_range[1])
    if not (np.isfinite(lo) and np.isfinite(hi) and 1.0 < lo < hi):
        raise ArmlabInputError(f"C range must satisfy 1 < lo < hi, got {list(c_range)!r}")
    names = [f"B_{j}" for j in JOINT_LABELS] + [f"C_{j}" for j in JOINT_LABELS]
    bounds = [[float(B_MIN[i]), float(B_MAX[i])] for i in range(7)] + [[lo, hi]] * 7
    return {"num_vars": 14, "names": names, "bounds": bounds}


def evaluate(cost, X, progress=None, chunk: int = 256) -> np.ndarray:
    """E at every row [B (7), C (7)] of X."""
    Y = np.empty(len(X))
    for lo in range(0, len(X), chunk):
        sl = slice(lo, lo + chunk)
        Y[sl] = cost.energy_batch(X[sl, :7], C=X[sl, 7:])
        if progress is not None:
            progress(min(lo + chunk, len(X)))
    return Y


def run_sensitivity(cost, method: str = "sobol", samples: int | None = None, seed: int = 0,
                    c_range=DEFAULT_C_RANGE, progress=None) -> dict:
    """Indices with 95 % confidence intervals, and the verdict on "B dominates C"."""
    if method not in METHODS:
        raise ArmlabInputError(f"unknown method {method!r}: choose sobol or morris")
    prob = problem(c_range)
    start = time.perf_counter()
    if method == "sobol":
        from SALib.analyze import sobol as sobol_analyze
        from SALib.sample import sobol as sobol_sample

        n = samples or 256
        if n & (n - 1):
            raise ArmlabInputError(f"Sobol --samples must be a power of 2, got {n}")
        X = sobol_sample.sample(prob, n, calc_second_order=False, seed=seed)
        Y = evaluate(cost, X, progress)
        Si = sobol_analyze.analyze(prob, Y, calc_second_order=False, conf_level=0.95,
                                   num_resamples=200,
                                   # a Generator: SALib skips seeding for the int 0
                                   # (``if seed:``), which left the intervals random
                                   seed=np.random.default_rng(seed))
        idx = {"S1": Si["S1"], "S1_conf": Si["S1_conf"], "ST": Si["ST"],
               "ST_conf": Si["ST_conf"]}
        key = "ST"
    else:
        from SALib.analyze import morris as morris_analyze
        from SALib.sample import morris as morris_sample

        n = samples or 64
        X = morris_sample.sample(prob, n, num_levels=4, seed=seed)
        Y = evaluate(cost, X, progress)
        Si = morris_analyze.analyze(prob, X, Y, conf_level=0.95, num_resamples=200,
                                    num_levels=4, seed=seed)
        idx = {"mu": np.asarray(Si["mu"]), "mu_star": np.asarray(Si["mu_star"]),
               "sigma": np.asarray(Si["sigma"]), "mu_star_conf": np.asarray(Si["mu_star_conf"])}
        key = "mu_star"
    wall = time.perf_counter() - start
    val = np.asarray(idx[key], dtype=float)
    per_joint_B_over_C = (val[:7] / np.maximum(val[7:], 1e-300)).tolist()
    result = {
        "method": method, "samples": n, "evaluations": int(len(Y)), "seed": seed,
        "c_range": list(map(float, c_range)), "names": prob["names"], "bounds": prob["bounds"],
        "indices": {k: np.asarray(v, dtype=float).tolist() for k, v in idx.items()},
        "ranking_by": key,
        "sum_B": float(val[:7].sum()), "sum_C": float(val[7:].sum()),
        "B_over_C_per_joint": per_joint_B_over_C,
        "B_dominates_C": bool(val[:7].sum() > val[7:].sum()),
        "B_dominates_C_every_joint": bool(np.all(val[:7] > val[7:])),
        "energy_range_J": [float(Y.min()), float(Y.max())],
        "wall_s": wall,
    }
    return result
