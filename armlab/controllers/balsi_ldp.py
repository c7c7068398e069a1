"""BaLSI's laws (4.20) and (4.22) as least-distance programs, solved without a QP solver.

Used by the n-DOF identifier (armlab.controllers.balsi_chain), where the
interior-point QPs of armlab.controllers.balsi_update cost 10-30 ms at p = 44. Both
laws reduce to one least-distance program (LDP)

    min |z|   s.t.   lower <= th* + M z <= upper,      th = th* + M z,

which Lawson and Hanson's algorithm ("Solving Least Squares Problems", 1974, ch. 23)
solves exactly through one non-negative least-squares problem (scipy.optimize.nnls,
an active-set method with finite termination). It also proves infeasibility.

* (4.20) on the resolved eigen-directions ``U_k`` of ``G`` (``U_n`` the others): every
  point of ``{U_k^T th = U_k^T Z / lambda_k}`` is ``th* + U_n z`` with the projection
  ``th* = th_i + U_k (U_k^T Z / lambda_k - U_k^T th_i)``, and
  ``|th - th_i|^2 = |th* - th_i|^2 + |z|^2``: ``M = U_n``.
* (4.22): ``|th - th_i|^2 + gamma |Z - G th|^2 = (th - th*)^T H (th - th*) + const`` with
  ``H = I + gamma G^2 = U diag(s^2) U^T`` and the unconstrained minimizer
  ``th* = U (U^T th_i + gamma lambda U^T Z) / s^2``: ``M = U diag(1/s)``. The entries of
  ``M`` are at most 1 however ill-conditioned ``H`` is (``s^2`` up to 1e11 here), which
  is why this form, not ``H`` itself, is handed to NNLS.

When ``th*`` is inside the box it is the answer (no NNLS at all). An LDP answer that
fails its feasibility check falls back to the parent's Clarabel QP.
"""

from __future__ import annotations

import numpy as np
from pydrake.solvers import SolutionResult
from scipy.optimize import nnls

from armlab.controllers.balsi_update import LeastIncrementUpdater


def least_distance(M, star, lower, upper):
    """``(code, th)`` of ``min |z| s.t. lower <= star + M z <= upper``, ``th = star + M z``.

    ``code``: ``kSolutionFound``, ``kInfeasibleConstraints`` (proved by the LDP) or
    ``None`` (numerical failure: the caller should use another method).
    """
    if np.all(star >= lower) and np.all(star <= upper):
        return SolutionResult.kSolutionFound, star.copy()
    if M.shape[1] == 0:
        return SolutionResult.kInfeasibleConstraints, star.copy()
    Gm = np.vstack([M, -M])                      # Gm z >= h
    h = np.concatenate([lower - star, star - upper])
    E = np.vstack([Gm.T, h[None, :]])
    f = np.zeros(E.shape[0])
    f[-1] = 1.0
    try:
        u, _ = nnls(E, f, maxiter=50 * E.shape[1])
    except RuntimeError:
        return None, star.copy()
    r = E @ u - f
    if abs(r[-1]) < 1e-12:
        return SolutionResult.kInfeasibleConstraints, star.copy()
    theta = star + M @ (-r[:-1] / r[-1])
    tol = 1e-9 * (1.0 + np.abs(upper - lower))
    if np.all(theta >= lower - tol) and np.all(theta <= upper + tol):
        return SolutionResult.kSolutionFound, np.clip(theta, lower, upper)
    return None, star.copy()


class LdpUpdater(LeastIncrementUpdater):
    """:class:`LeastIncrementUpdater` with (4.20) and (4.22) solved as LDPs (module doc)."""

    def _solve_exact(self, eig, U, Z, theta_prev, window):
        keep = eig > self.rank_rtol * max(float(eig[-1]), 0.0)
        keep &= eig > (0.0 if window is None else 2.0 * (window * self.excitation_floor) ** 2)
        Uk = U[:, keep]
        star = theta_prev + Uk @ ((Uk.T @ Z) / eig[keep] - Uk.T @ theta_prev)
        code, theta = least_distance(U[:, ~keep], star, self.lower, self.upper)
        if code is None:
            return super()._solve_exact(eig, U, Z, theta_prev, window)
        return code, theta, int(keep.sum())

    def _solve_relaxed(self, G, Z, theta_prev):
        eig, U = np.linalg.eigh(0.5 * (G + G.T))
        s2 = 1.0 + self.gamma * eig * eig
        star = U @ ((U.T @ theta_prev + self.gamma * eig * (U.T @ Z)) / s2)
        code, theta = least_distance(U / np.sqrt(s2), star, self.lower, self.upper)
        if code is None:
            return super()._solve_relaxed(G, Z, theta_prev)
        return code, theta
