"""BaLSI's laws (4.20) and (4.22) as least-distance programs, solved without a QP solver.

The n-DOF identifier (armlab.controllers.balsi_chain) works in coordinates
``th = L beta`` in which the least increment means the least change of the predicted
torque, while the box Theta is on the base parameters ``beta = T th`` (``T = L^-1``):
a polytope, not a box, in ``th``. Both laws reduce to one least-distance program (LDP)

    min |z|   s.t.   lower <= T (th* + M z) <= upper,      th = th* + M z,

which Lawson and Hanson's algorithm ("Solving Least Squares Problems", 1974, ch. 23)
solves exactly through one non-negative least-squares problem (scipy.optimize.nnls,
an active-set method with finite termination); it also proves infeasibility. About
0.5 ms at p = 43, against 10-30 ms for the interior-point QPs of
armlab.controllers.balsi_update.

* (4.20) on the resolved eigen-directions ``U_k`` of ``G`` (``U_n`` the others, the
  same resolution rule as armlab.controllers.balsi_update): every point of
  ``{U_k^T th = U_k^T Z / lambda_k}`` is ``th* + U_n z`` with the projection
  ``th* = th_i + U_k (U_k^T Z / lambda_k - U_k^T th_i)``, and
  ``|th - th_i|^2 = |th* - th_i|^2 + |z|^2``: ``M = U_n``.
* (4.22): ``|th - th_i|^2 + gamma |Z - G th|^2 = (th - th*)^T H (th - th*) + const`` with
  ``H = I + gamma G^2 = U diag(s^2) U^T`` and the unconstrained minimizer
  ``th* = U (U^T th_i + gamma lambda U^T Z) / s^2``: ``M = U diag(1/s)``, whose entries
  are at most 1 however ill-conditioned ``H`` is (``s^2`` up to 1e11 here).

``auto`` solves (4.20) and falls back to (4.22) when (4.20)'s set misses Theta, as the
seed prescribes; a numerical failure of the LDP holds the estimate and says so.
"""

from __future__ import annotations

import math
import time

import numpy as np
from scipy.optimize import nnls

from armlab.controllers.balsi_update import LAWS, UpdateResult, check_box
from armlab.errors import ArmlabInputError

FOUND, INFEASIBLE, FAILED = "found", "infeasible", "LDP failed"


def least_distance(N, c, lower, upper):
    """``(status, z)`` of ``min |z| s.t. lower <= c + N z <= upper``."""
    if np.all(c >= lower) and np.all(c <= upper):
        return FOUND, np.zeros(N.shape[1])
    if N.shape[1] == 0:
        return INFEASIBLE, np.zeros(0)
    Gm = np.vstack([N, -N])                      # Gm z >= h
    h = np.concatenate([lower - c, c - upper])
    E = np.vstack([Gm.T, h[None, :]])
    f = np.zeros(E.shape[0])
    f[-1] = 1.0
    try:
        u, _ = nnls(E, f, maxiter=50 * E.shape[1])
    except RuntimeError:
        return FAILED, np.zeros(N.shape[1])
    r = E @ u - f
    if abs(r[-1]) < 1e-12:
        return INFEASIBLE, np.zeros(N.shape[1])
    z = -r[:-1] / r[-1]
    x = c + N @ z
    tol = 1e-9 * (1.0 + np.abs(upper - lower))
    if np.all(x >= lower - tol) and np.all(x <= upper + tol):
        return FOUND, z
    return FAILED, np.zeros(N.shape[1])


class LdpUpdater:
    """The update laws of BaLSI, (4.20) and/or (4.22), in coordinates ``th``.

    Args:
        lower, upper: the box Theta on ``T th``.
        gamma: weight of (4.22) (> 0).
        law: ``"auto"``, ``"relaxed"`` or ``"exact"`` (armlab.controllers.balsi_update).
        rank_rtol: eigenvalues of ``G`` below ``rank_rtol`` times the largest are not
            resolved by (4.20).
        excitation_floor: nor those with ``sqrt(lambda / 2) / W`` below it (the RMS
            variation of the data along the direction over a window of ``W`` s).
        transform: ``T`` (p x p), default the identity.
    """

    def __init__(self, lower, upper, gamma: float = 1.0, law: str = "auto",
                 rank_rtol: float = 1e-6, excitation_floor: float = 1e-9, transform=None):
        if law not in LAWS:
            raise ArmlabInputError(f"unknown update law {law!r}; choose from {', '.join(LAWS)}")
        if isinstance(gamma, bool) or not isinstance(gamma, (int, float)) \
                or not math.isfinite(gamma) or gamma <= 0:
            raise ArmlabInputError(f"gamma must be a positive finite number, got {gamma!r}")
        if isinstance(excitation_floor, bool) or not isinstance(excitation_floor, (int, float)) \
                or not math.isfinite(excitation_floor) or excitation_floor < 0:
            raise ArmlabInputError(
                f"excitation_floor must be a finite number >= 0, got {excitation_floor!r}")
        if not isinstance(rank_rtol, (int, float)) or not 0 < rank_rtol < 1:
            raise ArmlabInputError(f"rank_rtol must be in (0, 1), got {rank_rtol!r}")
        self.lower, self.upper = check_box(lower, upper, np.asarray(lower).size)
        self.n = self.lower.size
        self.T = np.eye(self.n) if transform is None else np.asarray(transform, float)
        if self.T.shape != (self.n, self.n):
            raise ArmlabInputError(f"transform must be {self.n}x{self.n}")
        self.gamma, self.law = float(gamma), law
        self.rank_rtol, self.excitation_floor = float(rank_rtol), float(excitation_floor)

    def _inside(self, th) -> bool:
        x = self.T @ th
        return bool(np.all(x >= self.lower) and np.all(x <= self.upper))

    def _exact(self, eig, U, Z, th_prev, window):
        keep = eig > self.rank_rtol * max(float(eig[-1]), 0.0)
        keep &= eig > (0.0 if window is None else 2.0 * (window * self.excitation_floor) ** 2)
        Uk = U[:, keep]
        star = th_prev + Uk @ ((Uk.T @ Z) / eig[keep] - Uk.T @ th_prev)
        M = U[:, ~keep]
        status, z = least_distance(self.T @ M, self.T @ star, self.lower, self.upper)
        return status, star + M @ z, int(keep.sum())

    def _relaxed(self, eig, U, Z, th_prev):
        s2 = 1.0 + self.gamma * eig * eig
        star = U @ ((U.T @ th_prev + self.gamma * eig * (U.T @ Z)) / s2)
        M = U / np.sqrt(s2)
        status, z = least_distance(self.T @ M, self.T @ star, self.lower, self.upper)
        return status, star + M @ z

    def update(self, G, Z, theta_prev, window: float | None = None) -> UpdateResult:
        """``th(tau_{i+1})`` from ``G``, ``Z`` (in ``th`` coordinates) and ``th(tau_i)``."""
        start = time.perf_counter()
        G = np.asarray(G, dtype=float)
        Z = np.asarray(Z, dtype=float)
        th_prev = np.asarray(theta_prev, dtype=float)
        if G.shape != (self.n, self.n) or Z.shape != (self.n,):
            raise ArmlabInputError(f"G must be {self.n}x{self.n} and Z of length {self.n}, "
                                   f"got {G.shape} and {Z.shape}")
        if not (np.all(np.isfinite(G)) and np.all(np.isfinite(Z))):
            return UpdateResult(th_prev.copy(), "hold", "non-finite data",
                                1e3 * (time.perf_counter() - start), np.full(self.n, np.nan), 0)
        eig, U = np.linalg.eigh(0.5 * (G + G.T))
        rank = 0
        status = "ok"

        def done(th, law, why):
            return UpdateResult(th, law, why, 1e3 * (time.perf_counter() - start), eig, rank)

        if self.law in ("auto", "exact"):
            found, th, rank = self._exact(eig, U, Z, th_prev, window)
            if found == FOUND and np.all(np.isfinite(th)):
                return done(th, "4.20", status)
            status = f"(4.20) {found}"
            if self.law == "exact":
                return done(th_prev.copy(), "hold", status)
        found, th = self._relaxed(eig, U, Z, th_prev)
        if found == FOUND and np.all(np.isfinite(th)):
            return done(th, "4.22", status)
        return done(th_prev.copy(), "hold", f"{status}; (4.22) {found}")
