"""(2.24) in Drake's MathematicalProgram, solved by SNOPT or IPOPT with exact gradients.

Decision variables: B_n = B x 10^4 (2.25), bounded by (2.15)-(2.16). The cost is a
Python callback: when a solver asks for derivatives it receives AutoDiffXd values;
we then return E with dE/dB_n from :meth:`EnergyCost.gradient` (exact) chained with
the incoming derivatives. Multi-start: the nominal B and ``starts - 1`` seeded
uniform draws in the box; the best local optimum is the reference that ES and GA are
judged against.

``limits=True`` replaces the seed's upper bound B_max (which the seed says stands in
for torque saturation) by the URDF's limits themselves: the velocity limit, exactly,
as an upper bound on each B_i (max_t |qd_i| = |A_i| B_i^(1/C_i) f(C_i)), and the
effort limits as constraints max_k |tau_i(k)| <= effort_i (gradient at the maximizing
sample). :func:`limit_bounds` reports how far B_max is from those limits.
"""

from __future__ import annotations

import time

import numpy as np

from armlab.errors import ArmlabInputError
from armlab.optimization.trajectory import (
    B_MAX,
    B_MIN,
    JOINT_LABELS,
    denormalize,
    normalize,
)

SOLVERS = ("snopt", "ipopt")


def make_solver(name: str):
    from pydrake.solvers import IpoptSolver, SnoptSolver

    if name not in SOLVERS:
        raise ArmlabInputError(f"unknown NLP solver {name!r}: choose snopt or ipopt")
    s = SnoptSolver() if name == "snopt" else IpoptSolver()
    if not s.available() or not s.enabled():
        raise ArmlabInputError(f"solver {name!r} is not available in this Drake build")
    return s


def solver_options(name: str):
    """Solver settings. E is ~35 J while dE/dB_n is ~1e-3 J per unit: IPOPT's
    convergence test works on the unscaled gradient, so its objective is scaled to
    make that gradient O(1); its adaptive barrier update copes with the kinks of |.|.
    SNOPT keeps its defaults."""
    from pydrake.solvers import IpoptSolver, SolverOptions

    opts = SolverOptions()
    if name == "ipopt":
        sid = IpoptSolver().solver_id()
        opts.SetOption(sid, "obj_scaling_factor", 1000.0)
        opts.SetOption(sid, "mu_strategy", "adaptive")
        opts.SetOption(sid, "max_iter", 500)
        opts.SetOption(sid, "print_level", 0)
        opts.SetOption(sid, "bound_relax_factor", 0.0)  # solutions exactly within (2.15)
    return opts


def autodiff_cost(x, value_and_grad):
    """Evaluate a scalar function on floats or AutoDiffXd (chain rule on the gradient)."""
    from pydrake.autodiffutils import AutoDiffXd, ExtractGradient, ExtractValue

    if x.dtype == object:
        xv = ExtractValue(x).reshape(-1)
        dx = ExtractGradient(x)
        val, grad = value_and_grad(xv)
        return AutoDiffXd(val, grad @ dx)
    return value_and_grad(np.asarray(x, dtype=float), need_grad=False)[0]


def effort_peaks(cost, B):
    """max_k |tau_i(k)| / effort_i per joint and its gradient (7 x 7) in B_n."""
    tau, dtau = cost.torque_sensitivity(B, bounded=False)
    k = np.argmax(np.abs(tau), axis=0)
    idx = np.arange(7)
    peak = np.abs(tau[k, idx])
    sgn = np.sign(tau[k, idx])
    # d peak_i / d B_j = sgn_i dtau_i(k_i)/dB_j
    jac = (sgn[:, None] * dtau[k, :, idx]) / cost.effort_limits[:, None]
    return peak / cost.effort_limits, jac * 1e-4


def limit_bounds(cost) -> dict:
    """Per joint, the largest B_i allowed by the URDF limits, the other B at nominal.

    Velocity: exact (:meth:`SCurve.velocity_limit_bound`). Effort: bisection on
    max_k |tau(k)| <= effort over every joint, searched up to the velocity bound.
    """
    traj = cost.trajectory
    bv = traj.velocity_limit_bound(cost.velocity_limits)
    be = np.empty(7)
    for i in range(7):
        def ok(b):
            B = traj.B.copy()
            B[i] = b
            tau, qd = cost.torques(B[None, :])
            act = tau[0] + cost.damping[None, :] * qd[0]
            return bool(np.all(np.abs(act) <= cost.effort_limits[None, :]))

        lo, hi = traj.B[i], bv[i]
        if ok(hi):
            be[i] = np.inf  # velocity binds first
            continue
        for _ in range(40):
            mid = np.sqrt(lo * hi)
            lo, hi = (mid, hi) if ok(mid) else (lo, mid)
        be[i] = lo
    return {"B_max": B_MAX.tolist(), "B_velocity_limit": bv.tolist(),
            "B_effort_limit": [None if not np.isfinite(x) else float(x) for x in be],
            "velocity_bound_over_B_max": (bv / B_MAX).tolist(),
            "joints": list(JOINT_LABELS)}


def solve_nlp(cost, seed: int = 0, starts: int = 8, solver: str = "snopt",
              limits: bool = False) -> dict:
    """Multi-start local solves of min E(B_n) in the box (or under the URDF limits)."""
    from pydrake.solvers import MathematicalProgram

    slv = make_solver(solver)
    lo = normalize(B_MIN)
    hi = normalize(B_MAX)
    if limits:
        hi = normalize(cost.trajectory.velocity_limit_bound(cost.velocity_limits))
    rng = np.random.default_rng(seed)
    x0s = [normalize(cost.trajectory.B)] + [rng.uniform(lo, np.minimum(hi, normalize(B_MAX)))
                                            for _ in range(starts - 1)]
    evals = [0]

    def energy_vg(xn, need_grad=True):
        evals[0] += 1
        # solvers may probe just outside the box (e.g. SNOPT with nonlinear constraints):
        # evaluate at the nearest point of the box, where the model is defined
        xn = np.clip(xn, lo, hi)
        if not need_grad:
            return cost.energy(denormalize(xn), bounded=False), None
        E, g = cost.gradient(denormalize(xn), bounded=False)
        return E, g * 1e-4

    runs = []
    start = time.perf_counter()
    for x0 in x0s:
        prog = MathematicalProgram()
        x = prog.NewContinuousVariables(7, "Bn")
        prog.AddBoundingBoxConstraint(lo, hi, x)
        prog.AddCost(lambda v: autodiff_cost(v, energy_vg), vars=x)
        if limits:
            def effort(v):
                from pydrake.autodiffutils import (
                    AutoDiffXd,
                    ExtractGradient,
                    ExtractValue,
                )

                if v.dtype == object:
                    xv = ExtractValue(v).reshape(-1)
                    val, jac = effort_peaks(cost, denormalize(np.clip(xv, lo, hi)))
                    dx = ExtractGradient(v)
                    return np.array([AutoDiffXd(val[i], jac[i] @ dx) for i in range(7)])
                return effort_peaks(cost, denormalize(np.clip(np.asarray(v, dtype=float),
                                                              lo, hi)))[0]

            prog.AddConstraint(effort, np.zeros(7), np.ones(7), x)
        prog.SetInitialGuess(x, x0)
        res = slv.Solve(prog, solver_options=solver_options(solver))
        xs = np.clip(res.GetSolution(x), lo, hi)  # the box is a hard constraint
        runs.append({"x0": x0.tolist(), "B_normalized": xs.tolist(),
                     "energy_J": cost.energy(denormalize(xs), bounded=False),
                     "success": bool(res.is_success()),
                     "status": str(res.get_solution_result())})
    wall = time.perf_counter() - start
    ok = [r for r in runs if r["success"]] or runs
    best = min(ok, key=lambda r: r["energy_J"])
    minima = sorted({round(r["energy_J"], 4) for r in runs})
    return {"B": denormalize(np.array(best["B_normalized"])), "runs": runs,
            "distinct_minima_J": minima, "evaluations": evals[0], "wall_s": wall,
            "solver": solver, "limits": limits}
