"""The BaLSI parameter update: least-increment laws (4.20) and (4.22) as convex QPs.

Both are solved with Drake's MathematicalProgram and Clarabel over a box ``Theta``:

* (4.22), relaxed: ``min |th - th_i|^2 + gamma |Z - G th|^2`` s.t. ``th in Theta``.
  Strictly convex for every ``G``, so a singular ``G`` is harmless: directions ``G``
  does not see keep their old value. Written as is, its Hessian
  ``2(I + gamma G^T G)`` has condition number up to ``1 + gamma lambda_max^2`` (about
  1e11 here), and an interior-point solver's tolerance then swamps the ``|th - th_i|^2``
  term along the unexcited directions. armlab solves the equivalent QP
  ``min |th - th_i|^2 + |y|^2`` s.t. ``y = sqrt(gamma) (G th - Z)``, whose Hessian is
  the identity.
* (4.20), exact: ``min |th - th_i|^2`` s.t. ``Z = G th``, ``th in Theta``. The data are
  integrals computed by an integrator, so ``Z = G theta`` holds to the integration
  error, not to round-off, and a nearly singular ``G`` would turn that error into a
  large one in ``th``. armlab therefore imposes ``Z = G th`` on the eigen-directions of
  ``G`` it can resolve, ``u_k^T th = u_k^T Z / lambda_k`` for ``lambda_k > rank_rtol
  lambda_max``, and leaves the others to the least-increment objective, which keeps
  the previous estimate along them: directions the data have not excited do not move.
  A direction is also left alone when its excitation is at round-off level in absolute
  terms: ``G = 2 W^2 Cov(B)`` over a window of ``W`` s, so ``sqrt(lambda_k / 2) / W`` is
  the RMS variation of the momentum regressor along ``u_k``; below
  ``excitation_floor`` (default 1e-9, momentum units per unit parameter) the identity
  ``Z = G theta`` is swamped by the round-off of ``tau - G(q)`` (an arm resting on an
  equilibrium gives ``lambda ~ 1e-32``).
  (In exact arithmetic ``u^T Z = 0`` along the null space of ``G``, so nothing is
  dropped that the equation constrains.) When the resulting set misses ``Theta`` (the
  solver proves infeasibility) the update falls back to (4.22), as the seed prescribes.

Both programs are built once; an update only rewrites their coefficients. Non-finite
data or a solver failure hold the previous estimate and say so in the result.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from pydrake.solvers import (
    ClarabelSolver,
    MathematicalProgram,
    SolutionResult,
    SolverOptions,
)

from armlab.errors import ArmlabInputError
from armlab.validation import as_vector

LAWS = ("auto", "relaxed", "exact")
_TOL = 1e-10


@dataclass(frozen=True)
class UpdateResult:
    """One update: the new estimate and how it was obtained.

    ``law`` is ``"4.20"``, ``"4.22"`` or ``"hold"``; ``status`` explains a fallback.
    """

    theta: np.ndarray
    law: str
    status: str
    solve_ms: float
    g_eigenvalues: np.ndarray
    rank: int = 0


def check_box(lower, upper, n: int) -> tuple[np.ndarray, np.ndarray]:
    lower = as_vector("theta_lower", lower, n)
    upper = as_vector("theta_upper", upper, n)
    bad = np.flatnonzero(lower >= upper)
    if bad.size:
        k = bad[0]
        raise ArmlabInputError(
            f"Theta is empty: theta_lower[{k}] = {lower[k]} >= theta_upper[{k}] = {upper[k]}")
    return lower, upper


def check_in_box(name: str, theta, lower, upper) -> np.ndarray:
    theta = as_vector(name, theta, lower.size)
    out = np.flatnonzero((theta < lower) | (theta > upper))
    if out.size:
        k = out[0]
        raise ArmlabInputError(
            f"{name}[{k}] = {theta[k]} is outside Theta = [{lower[k]}, {upper[k]}]")
    return theta


class LeastIncrementUpdater:
    """The update law of BaLSI, (4.20) and/or (4.22).

    Args:
        lower, upper: the box ``Theta``.
        gamma: weight of (4.22) (> 0).
        law: ``"auto"`` (4.20) when its constraint set is non-empty, else (4.22);
            ``"relaxed"`` always (4.22); ``"exact"`` (4.20), holding the estimate
            when the set is empty.
        rank_rtol: eigenvalues of ``G`` below ``rank_rtol`` times the largest are not
            resolved by (4.20).
        excitation_floor: absolute floor of (4.20), see above (used when the window
            length is passed to :meth:`update`).
    """

    def __init__(self, lower, upper, gamma: float = 1.0, law: str = "auto",
                 rank_rtol: float = 1e-6, excitation_floor: float = 1e-9):
        if law not in LAWS:
            raise ArmlabInputError(f"unknown update law {law!r}; choose from {', '.join(LAWS)}")
        if not isinstance(gamma, (int, float)) or not math.isfinite(gamma) or gamma <= 0:
            raise ArmlabInputError(f"gamma must be a positive finite number, got {gamma!r}")
        if not isinstance(rank_rtol, (int, float)) or not math.isfinite(rank_rtol) \
                or not 0 < rank_rtol < 1:
            raise ArmlabInputError(f"rank_rtol must be in (0, 1), got {rank_rtol!r}")
        self.lower, self.upper = check_box(lower, upper, np.asarray(lower).size)
        self.n = self.lower.size
        self.gamma = float(gamma)
        self.law = law
        self.rank_rtol = float(rank_rtol)
        if not isinstance(excitation_floor, (int, float)) or not math.isfinite(excitation_floor) \
                or excitation_floor < 0:
            raise ArmlabInputError(
                f"excitation_floor must be a finite number >= 0, got {excitation_floor!r}")
        self.excitation_floor = float(excitation_floor)
        n = self.n
        self._solver = ClarabelSolver()
        self._options = SolverOptions()
        for key in ("tol_gap_abs", "tol_gap_rel", "tol_feas", "tol_ktratio"):
            self._options.SetOption(self._solver.id(), key, _TOL)
        # (4.22) with the residual y = sqrt(gamma) (G th - Z) as a variable
        self._relaxed = MathematicalProgram()
        self._x_r = self._relaxed.NewContinuousVariables(n, "theta")
        self._y_r = self._relaxed.NewContinuousVariables(n, "y")
        xy = np.concatenate([self._x_r, self._y_r])
        self._cost_r = self._relaxed.AddQuadraticCost(2.0 * np.eye(2 * n), np.zeros(2 * n), xy,
                                                      is_convex=True)
        self._res_r = self._relaxed.AddLinearEqualityConstraint(
            np.hstack([np.zeros((n, n)), -np.eye(n)]), np.zeros(n), xy)
        self._relaxed.AddBoundingBoxConstraint(self.lower, self.upper, self._x_r)
        # (4.20)
        self._exact = MathematicalProgram()
        self._x_e = self._exact.NewContinuousVariables(n, "theta")
        self._cost_e = self._exact.AddQuadraticCost(2.0 * np.eye(n), np.zeros(n), self._x_e,
                                                    is_convex=True)
        self._eq = self._exact.AddLinearConstraint(np.eye(n), np.full(n, -np.inf),
                                                     np.full(n, np.inf), self._x_e)
        self._exact.AddBoundingBoxConstraint(self.lower, self.upper, self._x_e)

    def _solve(self, prog, x, guess):
        result = self._solver.Solve(prog, guess, self._options)
        return result.get_solution_result(), result.GetSolution(x)

    def _solve_exact(self, eig, U, Z, theta_prev, window):
        keep = eig > self.rank_rtol * max(float(eig[-1]), 0.0)
        keep &= eig > (0.0 if window is None else 2.0 * (window * self.excitation_floor) ** 2)
        A = np.zeros((self.n, self.n))
        lo = np.full(self.n, -np.inf)
        hi = np.full(self.n, np.inf)
        A[keep] = U[:, keep].T
        lo[keep] = hi[keep] = (U[:, keep].T @ Z) / eig[keep]
        if not keep.any():            # nothing resolved: (4.20) is solved by theta_i itself
            inside = np.all(theta_prev >= self.lower) and np.all(theta_prev <= self.upper)
            if inside:
                return SolutionResult.kSolutionFound, theta_prev.copy(), 0
        self._eq.evaluator().UpdateCoefficients(A, lo, hi)
        self._cost_e.evaluator().UpdateCoefficients(2.0 * np.eye(self.n), -2.0 * theta_prev)
        code, theta = self._solve(self._exact, self._x_e, theta_prev)
        return code, theta, int(keep.sum())

    def _solve_relaxed(self, G, Z, theta_prev):
        n = self.n
        r = math.sqrt(self.gamma)
        self._res_r.evaluator().UpdateCoefficients(np.hstack([r * G, -np.eye(n)]), r * Z)
        self._cost_r.evaluator().UpdateCoefficients(
            2.0 * np.eye(2 * n), np.concatenate([-2.0 * theta_prev, np.zeros(n)]))
        guess = np.concatenate([theta_prev, r * (G @ theta_prev - Z)])
        result = self._solver.Solve(self._relaxed, guess, self._options)
        return result.get_solution_result(), result.GetSolution(self._x_r)

    def update(self, G, Z, theta_prev, window: float | None = None) -> UpdateResult:
        """``theta_hat(tau_{i+1})`` from ``G(tau_{i+1})``, ``Z(tau_{i+1})`` and ``theta_hat(tau_i)``.

        ``window``: ``tau_{i+1} - t0`` in s, for the excitation floor of (4.20).
        """
        start = time.perf_counter()
        G = np.asarray(G, dtype=float)
        Z = np.asarray(Z, dtype=float)
        theta_prev = np.asarray(theta_prev, dtype=float)
        if G.shape != (self.n, self.n) or Z.shape != (self.n,):
            raise ArmlabInputError(f"G must be {self.n}x{self.n} and Z of length {self.n}, "
                                   f"got {G.shape} and {Z.shape}")
        if not (np.all(np.isfinite(G)) and np.all(np.isfinite(Z))):
            return UpdateResult(theta_prev.copy(), "hold", "non-finite data",
                                1e3 * (time.perf_counter() - start), np.full(self.n, np.nan), 0)
        G = 0.5 * (G + G.T)
        eig, U = np.linalg.eigh(G)
        status = "ok"
        rank = 0

        def done(theta, law, why=status):
            return UpdateResult(theta, law, why, 1e3 * (time.perf_counter() - start), eig, rank)

        if self.law in ("auto", "exact"):
            code, theta, rank = self._solve_exact(eig, U, Z, theta_prev, window)
            if code == SolutionResult.kSolutionFound and np.all(np.isfinite(theta)):
                return done(np.clip(theta, self.lower, self.upper), "4.20")
            status = f"(4.20) {code.name.lstrip('k')}"
            if self.law == "exact":
                return done(theta_prev.copy(), "hold", status)
        code, theta = self._solve_relaxed(G, Z, theta_prev)
        if code == SolutionResult.kSolutionFound and np.all(np.isfinite(theta)):
            return done(np.clip(theta, self.lower, self.upper), "4.22", status)
        return done(theta_prev.copy(), "hold", f"{status}; (4.22) {code.name.lstrip('k')}")
