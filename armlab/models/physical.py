"""The physically consistent arm nearest to an estimate of its base parameters.

An identifier's base-parameter estimate (BaLSI's least increment, a least-squares fit)
is free to leave the set of parameters any real arm has: on the Baxter, estimates from
a few seconds of pick-and-place data give an M(q) that is indefinite at configurations
the data never visited, and the articulated-body recursion the predictors step
(:mod:`armlab.models.kernels.aba`) divides by what should be inertias. A link's
inertial parameters are physically consistent iff its pseudo-inertia

    J = [[Sigma, h], [h^T, m]],   Sigma = tr(I_o)/2 * 1 - I_o,   h = m c

is positive semi-definite (Wensing, Kim, Slotine, "Linear matrix inequalities for
physically consistent inertial parameter identification", IEEE RA-L 2018), with I_o the
rotational inertia about the link frame's origin. :func:`physical_parameters` solves

    min_theta  (K theta - beta)^T H (K theta - beta) + w |(theta - theta_ref) / s|^2
    s.t.       J_i(theta) >= margin * 1 for every link,

a semidefinite program (Drake's MathematicalProgram, Clarabel): H is the joint-relative
torque metric :func:`joint_metric` (the first term is the mean squared relative
joint-torque difference between the estimate and the result), the small
second term picks one arm among those with the same base parameters, nearest the
reference (the model before the estimate). When the estimate is itself consistent the
result reproduces it to the solver's tolerance.
"""

from __future__ import annotations

import logging

import numpy as np

from armlab.errors import ArmlabInputError

#: Weight of the tie-break towards the reference, relative to the torque metric.
TIE_WEIGHT = 1e-9
#: Clarabel's gap and feasibility tolerances (its defaults, 1e-8, leave wrist-scale
#: parameters unresolved).
SOLVER_TOL = 1e-11
#: J >= margin * 1, kg m^2 (a strictly positive mass and inertia; 1 g cm^2 scale).
MARGIN = 1e-7


def pseudo_inertia(pi) -> np.ndarray:
    """The 4x4 pseudo-inertia of one link's 10 parameters (numbers or expressions)."""
    m, hx, hy, hz, ixx, ixy, iyy, ixz, iyz, izz = (pi[k] for k in range(10))
    half = 0.5 * (ixx + iyy + izz)
    rows = [[half - ixx, -1.0 * ixy, -1.0 * ixz, hx],
            [-1.0 * ixy, half - iyy, -1.0 * iyz, hy],
            [-1.0 * ixz, -1.0 * iyz, half - izz, hz],
            [hx, hy, hz, m]]
    return np.array(rows, dtype=object if not isinstance(m, (int, float, np.floating))
                    else float)


def is_consistent(theta, links: int, margin: float = 0.0) -> bool:
    """Every link's pseudo-inertia >= margin (numbers)."""
    theta = np.asarray(theta, float)
    return all(np.linalg.eigvalsh(pseudo_inertia(theta[10 * j:10 * j + 10])).min() >= margin
               for j in range(links))


_METRICS: dict = {}


def joint_metric(model) -> np.ndarray:
    """``H_J = mean(Y_b^T W Y_b)`` over the BaseRegressor's random states, each joint's
    torque weighted by ``1 / mean(tau_j^2)`` of the model's own arm (its reference
    parameters): the relative torque error, joint by joint. The plain torque metric
    weighs a wrist roll with 3e-4 kg m^2 of inertia not at all next to the shoulder;
    a predictor, which integrates M^-1 (...), needs every joint right relative to its
    own torques."""
    key = id(model)
    if key not in _METRICS:
        Q, V, A = model.full.random_states(200, seed=2)
        beta = model.of_theta(model.full.parameters_of())
        Ys = [model.torque(q, v, a) for q, v, a in zip(Q, V, A)]
        tau2 = np.mean([np.square(Y @ beta) for Y in Ys], axis=0)
        w = 1.0 / np.maximum(tau2, 1e-12 * tau2.max())
        H = sum((Y * w[:, None]).T @ Y for Y in Ys) / (len(Ys) * model.n)
        _METRICS[key] = (model, H)  # the model is kept alive: ids stay unique
    return _METRICS[key][1]


def physical_parameters(model, beta, theta_ref) -> np.ndarray:
    """The full inertial parameters of the consistent arm nearest ``beta`` (module
    docstring); ``model`` a BaseRegressor without friction parameters, ``theta_ref`` the
    reference arm's full parameters."""
    from pydrake.solvers import ClarabelSolver, MathematicalProgram, SolverOptions

    full = model.full
    if full.n_params != full.n_inertial:
        raise ArmlabInputError("the physical projection takes inertial parameters only")
    beta = np.asarray(beta, float)
    ref = np.asarray(theta_ref, float)
    K, H = model.base.K, joint_metric(model)
    # unknowns x = (theta - theta_ref) / s, unit scale; the cost normalized to O(1): the
    # metric spans eight decades (shoulder against wrist roll), and a solver's
    # tolerances are absolute
    s = np.maximum(np.abs(ref), 1e-3 * np.abs(ref).max())
    A = K * s[None, :]
    r0 = K @ ref - beta
    Hn = H / np.linalg.eigvalsh(A.T @ H @ A).max()
    prog = MathematicalProgram()
    x = prog.NewContinuousVariables(full.n_params, "x")
    Q = 2.0 * (A.T @ Hn @ A + TIE_WEIGHT * np.eye(full.n_params))
    b = 2.0 * (A.T @ Hn @ r0)
    prog.AddQuadraticCost(Q, b, x, is_convex=True)
    th = [ref[k] + s[k] * x[k] for k in range(full.n_params)]  # expressions, one by one
    for j in range(full.links):
        J = pseudo_inertia(th[10 * j:10 * j + 10])
        for k in range(4):
            J[k, k] = J[k, k] - MARGIN
        prog.AddPositiveSemidefiniteConstraint(J)
    for tol in (SOLVER_TOL, None):  # tight first; Clarabel's defaults if that stalls
        options = SolverOptions()
        if tol is not None:
            for name in ("tol_gap_abs", "tol_gap_rel", "tol_feas"):
                options.SetOption(ClarabelSolver.id(), name, tol)
        logger = logging.getLogger("drake")
        level = logger.level
        logger.setLevel(max(level, logging.WARNING))  # a stalled tight solve is retried
        try:
            result = ClarabelSolver().Solve(prog, None, options)
        finally:
            logger.setLevel(level)
        if result.is_success():
            break
    if not result.is_success():
        raise ArmlabInputError(f"the physical projection failed: {result.get_solution_result()}")
    return ref + s * np.asarray(result.GetSolution(x), float)
