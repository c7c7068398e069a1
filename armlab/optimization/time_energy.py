"""Time-energy optimization (2.63)-(2.64): TE(B) = E(B) + gamma t_f(B), no B bounds.

Two models of the operation time t_f:

* ``fit``: the seed's fitted law (2.64), t_f = 2.3572 m^-0.3043 exp(-3.3883 m^0.6957),
  m = min_i B_i;
* ``settle``: from the trajectory itself, the time after which every joint stays
  within ``tol`` of its end point (analytic: t_i = (atanh(1 - tol/|A_i|)/B_i)^(1/C_i),
  t_f = max_i t_i). Default tol = 0.5 deg, about 1 % of the shortest joint travel
  (E1, 45.0 deg).

E is summed over max(8 s, t_f) (the motion's whole energy; after it settles the power
is ~0). "No bounds" (Sec. 2.6): the box B_n in [1, 20000] (B in [1e-4, 2]) is only a
numerical guard, and a result on it is flagged. The optimum is found by ES (as the
seed) and by SNOPT (multi-start) as the reference.
"""

from __future__ import annotations

import math
import time

import numpy as np

from armlab.errors import ArmlabInputError
from armlab.optimization.trajectory import denormalize, normalize

FIT = (2.3572, -0.3043, -3.3883, 0.6957)
GUARD = (1.0, 20000.0)  # normalized units
DEFAULT_TOL_DEG = 0.5
TF_MODELS = ("fit", "settle")


def tf_fit(B):
    """(2.64) and its gradient in B (nonzero at the smallest B only)."""
    B = np.asarray(B, dtype=float)
    i = int(np.argmin(B))
    c, p, q, r = FIT
    m = B[i]
    tf = c * m ** p * math.exp(q * m ** r)
    g = np.zeros(B.size)
    g[i] = tf * (p / m + q * r * m ** (r - 1.0))
    return tf, g


def tf_settle(traj, B, tol_rad):
    """Settling time of the slowest joint and its gradient in B."""
    B = np.asarray(B, dtype=float)
    t = traj.settle_time(tol_rad, B)
    i = int(np.argmax(t))
    g = np.zeros(B.size)
    g[i] = -t[i] / (traj.C[i] * B[i])
    return float(t[i]), g


class TimeEnergy:
    """TE(B) = E(B) + gamma t_f(B) of (2.63) for one t_f model."""

    def __init__(self, cost, gamma: float = 5.0, tf_model: str = "fit",
                 tol_deg: float = DEFAULT_TOL_DEG):
        if not (isinstance(gamma, (int, float)) and math.isfinite(gamma) and gamma >= 0):
            raise ArmlabInputError(f"gamma must be a finite number >= 0, got {gamma!r}")
        if tf_model not in TF_MODELS:
            raise ArmlabInputError(f"unknown t_f model {tf_model!r}: choose fit or settle")
        self.cost, self.gamma, self.tf_model = cost, float(gamma), tf_model
        self.tol_rad = math.radians(tol_deg)
        self._costs = {cost.N: cost}
        self.evaluations = 0

    def tf(self, B):
        if self.tf_model == "fit":
            return tf_fit(B)
        return tf_settle(self.cost.trajectory, B, self.tol_rad)

    def _cost_for(self, tf):
        from armlab.optimization.energy import EnergyCost

        base = self.cost
        N = max(base.N, int(math.ceil(tf / base.dt - 1e-9)))
        if N not in self._costs:
            self._costs[N] = EnergyCost(base.options, base.trajectory, N, base.dt, base.arm)
        return self._costs[N]

    def parts(self, B):
        tf, _ = self.tf(B)
        E = self._cost_for(tf).energy(B, bounded=False)
        return E, tf

    def value(self, B) -> float:
        self.evaluations += 1
        E, tf = self.parts(B)
        return E + self.gamma * tf

    def value_and_gradient(self, B):
        self.evaluations += 1
        tf, gtf = self.tf(B)
        E, gE = self._cost_for(tf).gradient(B, bounded=False)
        return E + self.gamma * tf, gE + self.gamma * gtf


def optimize_time_energy(cost, gamma=5.0, tf_model="fit", tol_deg=DEFAULT_TOL_DEG,
                         seed=0, starts=6, progress=None, max_iterations=8000) -> dict:
    """ES (2.26)-(2.30) and SNOPT on (2.63); nominal and both optima with E and t_f."""
    from pydrake.solvers import MathematicalProgram

    from armlab.optimization.extremum_seeking import es_design_for, estimate_map_scales, run_es
    from armlab.optimization.nlp import _autodiff_call, _options, _solver

    te = TimeEnergy(cost, gamma, tf_model, tol_deg)
    B0 = cost.trajectory.B
    lo, hi = np.full(7, GUARD[0]), np.full(7, GUARD[1])
    # SNOPT multi-start (reference)
    rng = np.random.default_rng(seed)
    x0s = [normalize(B0)] + [np.exp(rng.uniform(np.log(50.0), np.log(3000.0), 7))
                             for _ in range(starts - 1)]
    slv = _solver("snopt")
    t0 = time.perf_counter()

    def solve_from(x0):
        prog = MathematicalProgram()
        x = prog.NewContinuousVariables(7, "Bn")
        prog.AddBoundingBoxConstraint(lo, hi, x)

        def vg(xn, need_grad=True):
            B = denormalize(np.clip(xn, lo, hi))
            if not need_grad:
                return te.value(B), None
            v, g = te.value_and_gradient(B)
            return v, g * 1e-4

        prog.AddCost(lambda v: _autodiff_call(v, vg), vars=x)
        prog.SetInitialGuess(x, x0)
        res = slv.Solve(prog, solver_options=_options("snopt"))
        xs = np.clip(res.GetSolution(x), lo, hi)
        return te.value(denormalize(xs)), xs, bool(res.is_success())

    runs = [solve_from(x0) for x0 in x0s]
    nlp_wall = time.perf_counter() - t0
    nlp_evals = te.evaluations
    _, best_x, _ = min(runs, key=lambda r: r[0])
    # ES from the nominal B: the averaged scheme in u = ln B on the guard box, its gain
    # from the map's curvature at B0 (2n + 1 probes, counted), adapted online
    from armlab.optimization.es_design import DEFAULT_AMPLITUDE

    def te_n(Bn):
        return te.value(denormalize(Bn))

    te.evaluations = 0
    t0 = time.perf_counter()
    scales = estimate_map_scales(te_n, normalize(B0), lo, hi, DEFAULT_AMPLITUDE["averaged"],
                                 "log")
    design = es_design_for(normalize(B0), lo, hi, scales, max_iterations=max_iterations)
    r = run_es(design, te_n, progress)
    es_wall = time.perf_counter() - t0
    es_evals = te.evaluations
    # SNOPT once more, started at the ES optimum: is the ES point a local minimum of the
    # (nonsmooth) TE map, or does a gradient method still descend from it?
    polish = solve_from(np.asarray(r.B_hat))

    def row(B, label):
        E, tf = te.parts(B)
        rep = te._cost_for(tf).report(B, bounded=False)
        return {"label": label, "B": np.asarray(B).tolist(), "energy_J": E, "t_f_s": tf,
                "time_energy": E + gamma * tf,
                "limit_violations": rep.limit_violations}

    nominal = row(B0, "nominal")
    nominal_8s = dict(nominal, label="nominal (t_f = 8 s, as the seed)", t_f_s=8.0,
                      time_energy=nominal["energy_J"] + gamma * 8.0)
    es_row = row(denormalize(r.B_hat), "ES")
    nlp_row = row(denormalize(best_x), "SNOPT")
    polish_row = row(denormalize(polish[1]), "SNOPT from ES")
    for rw in (es_row, nlp_row, polish_row):
        rw["saving_pct_TE"] = 100 * (nominal["time_energy"] - rw["time_energy"]) / nominal[
            "time_energy"]
        rw["saving_pct_E"] = 100 * (nominal["energy_J"] - rw["energy_J"]) / nominal["energy_J"]
        rw["saving_pct_time"] = 100 * (nominal["t_f_s"] - rw["t_f_s"]) / nominal["t_f_s"]
        Bn = normalize(rw["B"])
        rw["on_guard_box"] = bool(np.any(np.isclose(Bn, GUARD[0])) or
                                  np.any(np.isclose(Bn, GUARD[1])))
    return {"gamma": gamma, "tf_model": tf_model,
            "tolerance_deg": tol_deg if tf_model == "settle" else None,
            "nominal": nominal, "nominal_tf_8s": nominal_8s, "es": es_row, "nlp": nlp_row,
            "nlp_from_es": polish_row,
            "es_iterations": r.iterations, "es_evaluations": es_evals,
            "es_design_evaluations": design.design_evaluations, "es_wall_s": es_wall,
            "es_stopped_by": r.stopped, "es_gain_adaptation": r.gain_adaptation,
            "es_design": design.describe(),
            "es_running_mean": float(r.history_mean[-1]),
            "nlp_evaluations": nlp_evals, "nlp_wall_s": nlp_wall,
            "nlp_minima": sorted({round(v, 4) for v, _, _ in runs}),
            "es_history_B_hat": r.history_B_hat, "es_history_cost": r.history_E,
            "es_history_mean": r.history_mean}
