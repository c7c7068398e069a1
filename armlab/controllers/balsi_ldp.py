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

Gate (``gate="residual"``; ``"none"`` is the plain rule above). An eigen-direction
``u_k`` of ``G`` passes the rank test above, and still the data may not determine
``u_k^T th`` well enough to move it. With ``r = Z - G th_true`` the error of the
estimate along ``u_k`` is ``u_k^T r / lambda_k``, and with ``e_i`` the residual of
the momentum identity at the quadrature nodes (``G = 2W sum w_i (B_i - m_B)^T (B_i -
m_B)``, the same for ``r``), Cauchy-Schwarz gives

    |u_k^T r| / lambda_k <= eps_k = sqrt(2 W R / lambda_k),   R = sum w_i |e_i - m_e|^2,

whatever the errors are (integration, quadrature, measurement noise, an unmodelled
torque). ``R`` is estimated from the batch itself: the least-squares residual of the
identity on the resolved directions, ``R_fit = (S - sum_k (u_k^T Z)^2 / lambda_k) /
(2W)`` with ``S = 2W sum w_i |A_i - m_A|^2``, scaled by ``m / (m - r)`` for ``m``
equations and ``r`` fitted directions (the regression estimate of a residual
variance), plus the rounding of that difference of sums (``m`` machine epsilons of
``S``): on the simulated arm the true residual (~1e-13 of ``S = 5e2``) is below it,
and the computed difference comes out negative. Before the data, all that is known of ``u_k^T th`` is that ``th`` is in
Theta: an interval of half-width ``w_k`` (interval arithmetic on the box). A
direction is used when the data pin it down at least as tightly, ``eps_k <= w_k``;
otherwise the estimate keeps its previous value along it (the least increment, as for
the unresolved directions). (Using a direction only when its change ``c_k`` exceeds
``2 eps_k``, so that the error along it cannot grow, was tried first: it holds the
directions the estimate already has nearly right, and the partial models it left
made the adaptive delay loop diverge.) A batch with no more equations than the
directions it resolves (``m <= r``) has no residual to judge it by and gives no
estimate at all (one Simpson hold interval of a 7-joint arm gives 14 equations; at the
numerical rank the 7-DOF runs' first events resolve all 14 and give none, while a
coarser threshold, 1e-9 relative, resolved 7-12 and let through estimates the residual
of the remaining 2-7 equations could not refute). Without
``S`` (a caller that does not pass it) the gate is off.

Uncertainty left (:class:`Uncertainty`, :func:`torque_bound`). The same Cauchy-Schwarz
argument bounds all directions at once: ``r = 2W sum w_i (B_i - m_B)^T (e_i - m_e)``
is ``2W`` times the weighted projection of the residuals onto the data, so
``r^T G^+ r <= 2W R``, i.e. with ``c_k = u_k^T Z / lambda_k`` the truth lies in the
ellipsoid ``sum_k lambda_k (u_k^T th_true - c_k)^2 <= 2W R`` (summed over any subset
of the directions with ``lambda_k > 0``; ``eps_k`` is its half-axis). Estimate and
truth are also both in Theta, whose extent along ``u_k`` is ``2 w_k``. The bound uses
the ellipsoid along the directions ``D`` where its half-axis is shorter than that
extent (``eps_k < 2 w_k``) and the box along the rest: on a regressor row ``y`` (``th``
coordinates) the error ``y (th - th_true)`` of an estimate ``th`` is at most::

    abs(sum_{k in D} (y u_k) o_k) + sqrt(2W R) norm((y u_k / sqrt(lambda_k))_{k in D})
        + sum_j |(y P T^-1)_j| (upper_j - lower_j),        o_k = u_k^T th - c_k,

with ``P`` the projection onto the directions not in ``D`` (the largest of a linear
function over an ellipsoid, and over the difference of two points of the box: no
larger than ``sum_{k not in D} |y u_k| 2 w_k``),
whatever the signs of the errors are; the rms of that over the rows bounds the rms
torque error. Without a residual to judge the batch by (too few equations) the box
alone. The bound is as sound as the batch's estimate ``R`` of its residual.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from scipy.optimize import nnls

from armlab.controllers.balsi_update import LAWS, UpdateResult, check_box
from armlab.errors import ArmlabInputError

FOUND, INFEASIBLE, FAILED = "found", "infeasible", "LDP failed"
GATES = ("none", "residual")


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


@dataclass(frozen=True)
class Uncertainty:
    """What a batch leaves unknown of ``th_true`` (module docstring): eigen-directions
    ``U`` (columns) and values ``eig`` of ``G``, the data's centres ``c`` along them,
    the ellipsoid's radius ``sqrt(2W R)`` used along ``data`` (a mask), the map
    ``Tinv`` from base parameters to ``th`` and the box's widths."""

    U: np.ndarray
    eig: np.ndarray
    c: np.ndarray
    radius: float
    data: np.ndarray
    Tinv: np.ndarray
    width: np.ndarray


def torque_bound(Y, unc: Uncertainty, th) -> tuple[float, float]:
    """``(bound, predicted)``: a bound on ``rms(Y (th - th_true))`` over the rows of
    ``Y`` (regressor rows in ``th`` coordinates, any stacking of samples) for any
    ``th_true`` consistent with ``unc``, and ``rms(Y th)``."""
    th = np.asarray(th, float)
    Yu = np.asarray(Y, float).reshape(-1, th.size) @ unc.U
    D = unc.data
    o = unc.U[:, D].T @ th - unc.c[D]
    per_row = np.abs(Yu[:, ~D] @ (unc.U[:, ~D].T @ unc.Tinv)) @ unc.width
    if D.any():
        per_row += np.abs(Yu[:, D] @ o) \
            + unc.radius * np.linalg.norm(Yu[:, D] / np.sqrt(unc.eig[D]), axis=1)
    return float(np.sqrt(np.mean(per_row ** 2))), float(np.sqrt(np.mean((Yu @ (unc.U.T @ th))
                                                                         ** 2)))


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
        gate: ``"none"`` or ``"residual"`` (module docstring; needs ``S`` and
            ``equations`` in :meth:`update`).
    """

    def __init__(self, lower, upper, gamma: float = 1.0, law: str = "auto",
                 rank_rtol: float = 1e-6, excitation_floor: float = 1e-9, transform=None,
                 gate: str = "none"):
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
        if gate not in GATES:
            raise ArmlabInputError(f"unknown gate {gate!r}; choose from {', '.join(GATES)}")
        self.gate = gate
        self._Tinv = np.linalg.inv(self.T)
        #: :class:`Uncertainty` after the last update; None with the gate off
        self.uncertainty = None
        self._radius = None

    def _inside(self, th) -> bool:
        x = self.T @ th
        return bool(np.all(x >= self.lower) and np.all(x <= self.upper))

    def _resolved(self, eig, window):
        keep = eig > self.rank_rtol * max(float(eig[-1]), 0.0)
        return keep & (eig > (0.0 if window is None
                              else 2.0 * (window * self.excitation_floor) ** 2))

    def _half_width(self, U) -> np.ndarray:
        """Half the extent of Theta along each column of ``U`` (``th`` coordinates)."""
        return 0.5 * np.abs(U.T @ self._Tinv) @ (self.upper - self.lower)

    def _gate(self, keep, eig, U, Z, th_prev, window, S, equations):
        """The directions of ``keep`` the batch determines (module docstring)."""
        if self.gate == "none" or S is None or window is None or not window > 0:
            return keep, "ok"
        r = int(keep.sum())
        if equations is None or equations <= r:
            self._radius = math.inf
            return np.zeros_like(keep), f"gated: {equations} equations for {r} directions"
        proj = U[:, keep].T @ Z
        # the fit's residual is a difference of sums of m terms: below their rounding
        # (m machine epsilons of S) it is not known, only bounded by it
        rounding = equations * np.finfo(float).eps * abs(float(S))
        fit = (max(float(S - np.sum(proj * proj / eig[keep])), 0.0) + rounding) / (2.0 * window)
        R = fit * equations / (equations - r)
        eps = np.sqrt(2.0 * window * R / np.where(keep, eig, np.inf))
        self._radius = math.sqrt(2.0 * window * R)      # the uncertainty left
        passed = keep & (eps <= self._half_width(U))
        return passed, f"gated: {int(passed.sum())}/{r} directions"

    def _left(self, eig, U, Z) -> Uncertainty:
        pos = np.where(eig > 0, eig, np.inf)
        extent = 2.0 * self._half_width(U)
        data = (eig > 0) & np.isfinite(self._radius) \
            & (self._radius < extent * np.sqrt(np.where(eig > 0, eig, 0.0)))
        return Uncertainty(U, eig, (U.T @ Z) / pos, self._radius, data, self._Tinv,
                           self.upper - self.lower)

    def _exact(self, eig, U, Z, th_prev, window, S=None, equations=None):
        keep, why = self._gate(self._resolved(eig, window), eig, U, Z, th_prev, window, S,
                               equations)
        Uk = U[:, keep]
        star = th_prev + Uk @ ((Uk.T @ Z) / eig[keep] - Uk.T @ th_prev)
        M = U[:, ~keep]
        status, z = least_distance(self.T @ M, self.T @ star, self.lower, self.upper)
        return status, star + M @ z, int(keep.sum()), why

    def _relaxed(self, eig, U, Z, th_prev):
        s2 = 1.0 + self.gamma * eig * eig
        star = U @ ((U.T @ th_prev + self.gamma * eig * (U.T @ Z)) / s2)
        M = U / np.sqrt(s2)
        status, z = least_distance(self.T @ M, self.T @ star, self.lower, self.upper)
        return status, star + M @ z

    def update(self, G, Z, theta_prev, window: float | None = None, S: float | None = None,
               equations: int | None = None) -> UpdateResult:
        """``th(tau_{i+1})`` from ``G``, ``Z`` (in ``th`` coordinates) and ``th(tau_i)``.

        ``window``: ``tau_{i+1} - t0`` (s); ``S``, ``equations``: the batch's ``2W sum
        w |A - m_A|^2`` and number of scalar equations, for the gate."""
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
        self.uncertainty = self._radius = None

        def done(th, law, why):
            if self._radius is not None:
                self.uncertainty = self._left(eig, U, Z)
            return UpdateResult(th, law, why, 1e3 * (time.perf_counter() - start), eig, rank)

        if self.law in ("auto", "exact"):
            found, th, rank, why = self._exact(eig, U, Z, th_prev, window, S, equations)
            if found == FOUND and np.all(np.isfinite(th)):
                return done(th, "4.20", why)
            status = f"(4.20) {found}"
            if self.law == "exact":
                return done(th_prev.copy(), "hold", status)
        found, th = self._relaxed(eig, U, Z, th_prev)
        if found == FOUND and np.all(np.isfinite(th)):
            return done(th, "4.22", status)
        return done(th_prev.copy(), "hold", f"{status}; (4.22) {found}")
