"""BaLSI for an n-DOF arm: sampled momentum data, discrete Z and G, event trigger.

The identity (momentum form, armlab.models.base_regressor): with the base parameters
``beta`` and the applied torque ``tau``,

    A(t) = int_t0^t (tau - known) dr,     B(t) = Phi_b(q(t), qd(t)) - int_t0^t D_b dr,

satisfy ``A(t) - A(s) = (B(t) - B(s)) beta``: (4.11)-(4.13) with the momentum as state.

Discrete time. The identifier samples every ``h`` s (the control period by default).
``tau`` is piecewise constant on that grid (a zero-order hold at a multiple of ``h``):
at sample ``t_j`` the ``applied_torque`` port still shows the torque held over
``[t_{j-1}, t_j)`` (Drake evaluates every update of one instant on the pre-update
context), so ``int tau`` is exact. That port is separate from everything else so that
the torque that actually acted can be wired in, e.g. the output of a delay line.
``int D_b`` and ``int known`` are trapezoidal; since ``D_b(q(t), qd(t))`` has a
continuous derivative, the composite error telescopes to ``h^2/12`` times the change of
that derivative over the window (no growth with the window length).

Z and G. The double integrals (4.16)-(4.17) over ``[t0, tau]^2`` are

    G = 2 W int (B - m_B)^T (B - m_B) dt,   Z = 2 W int (B - m_B)^T (A - m_A) dt,

with ``W = tau - t0`` and ``m`` the running (time-)means. Those integrals are kept by a
weighted Welford recursion over the trapezoid's nodes (each interval adds its two ends
with weight ``h/2``): O(n p^2) per sample, no history, no cancellation of large numbers.

Scaling. The identifier works on ``beta_s = scale * beta`` (scale: N m per unit of each
base parameter), so that the least increment ``|beta_s - beta_s,i|`` of (4.20)/(4.22)
and the relative rank test weigh parameters by their effect on the torque.

The trigger (4.8)-(4.10), checked at the samples: event ``i + 1`` at the first sample
with ``t >= tau_i + T`` or ``V(E) >= V(E(tau_i)) + a(E(tau_i)) + a_floor``. ``a_floor``
(default > 0) is not in the seed: with a positive-definite ``a`` and a run that starts
on the path (``E = 0``), (4.10) fires at the first sample, on no data; the floor
waits until the error caused by the wrong model reaches ``sqrt(a_floor)`` in ``V``'s
units, by which time the arm has moved and the data excite the parameters that
caused it. The new estimate is on ``theta_hat`` from the next sample on (one sample
of latency: the controller reads it before the identifier's update of the same
instant).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from pydrake.common.value import Value
from pydrake.solvers import SolutionResult
from pydrake.systems.framework import BasicVector, EventStatus, LeafSystem
from scipy.optimize import nnls

from armlab.controllers.balsi import BalsiEvent
from armlab.controllers.balsi_update import LeastIncrementUpdater, check_box, check_in_box
from armlab.errors import ArmlabInputError
from armlab.validation import positive_float


class MomentumGram:
    """Discrete accumulators of Z and G (pure NumPy; the LeafSystem stores ``.x``).

    Layout of the flat state ``x``: ``W``, ``J`` (n p), ``A`` (n), ``m_B`` (n p),
    ``m_A`` (n), ``M_BB`` (p p), ``M_BA`` (p), previous ``B`` (n p), ``A`` (n),
    ``D`` (n p), ``known`` (n).
    """

    def __init__(self, n: int, p: int):
        self.n, self.p = n, p
        sizes = [("W", 1), ("J", n * p), ("A", n), ("mB", n * p), ("mA", n), ("MBB", p * p),
                 ("MBA", p), ("pB", n * p), ("pA", n), ("pD", n * p), ("pk", n)]
        self.slices = {}
        k = 0
        for name, size in sizes:
            self.slices[name] = slice(k, k + size)
            k += size
        self.size = k

    def view(self, x, name):
        s = self.slices[name]
        v = x[s]
        if name in ("J", "mB", "pB", "pD"):
            return v.reshape(self.n, self.p)
        if name == "MBB":
            return v.reshape(self.p, self.p)
        return v

    def reset(self, Phi, D, known) -> np.ndarray:
        """State at the window start ``t0``: ``B(t0) = Phi(t0)``, ``A(t0) = 0``."""
        x = np.zeros(self.size)
        self.view(x, "pB")[:] = Phi
        self.view(x, "pD")[:] = D
        self.view(x, "pk")[:] = known
        return x

    @staticmethod
    def _add(x_W, mB, mA, MBB, MBA, w, B, A):
        W_new = x_W + w
        dB = B - mB
        dA = A - mA
        f = w / W_new
        mB += f * dB
        mA += f * dA
        g = w * x_W / W_new
        MBB += g * (dB.T @ dB)
        MBA += g * (dB.T @ dA)
        return W_new

    def step(self, x, h: float, Phi, D, known, tau) -> None:
        """Advance ``x`` in place over one interval of length ``h`` ending at the new
        sample (``Phi``, ``D``, ``known`` there; ``tau`` held over the interval)."""
        J = self.view(x, "J")
        A = self.view(x, "A")
        pD, pk = self.view(x, "pD"), self.view(x, "pk")
        J += 0.5 * h * (pD + D)
        A += h * tau - 0.5 * h * (pk + known)
        B = Phi - J
        mB, mA = self.view(x, "mB"), self.view(x, "mA")
        MBB, MBA = self.view(x, "MBB"), self.view(x, "MBA")
        pB, pA = self.view(x, "pB"), self.view(x, "pA")
        W = x[0]
        W = self._add(W, mB, mA, MBB, MBA, 0.5 * h, pB, pA)
        W = self._add(W, mB, mA, MBB, MBA, 0.5 * h, B, A)
        x[0] = W
        pB[:] = B
        pA[:] = A
        pD[:] = D
        pk[:] = known

    def gram(self, x) -> tuple[np.ndarray, np.ndarray, float]:
        """``(G, Z, W)`` of (4.16)-(4.17) over the window so far."""
        W = float(x[0])
        MBB = self.view(x, "MBB")
        G = 2.0 * W * MBB
        return 0.5 * (G + G.T), 2.0 * W * self.view(x, "MBA").copy(), W


class ClosedFormUpdater(LeastIncrementUpdater):
    """:class:`LeastIncrementUpdater` with (4.20) solved exactly without a QP solver.

    On the resolved eigen-directions ``U_k`` of ``G`` (``U_n`` the others), every point
    of ``{U_k^T th = U_k^T Z / lambda_k}`` is ``th = th* + U_n y`` with the projection
    ``th* = th_i + U_k (U_k^T Z / lambda_k - U_k^T th_i)``, and
    ``|th - th_i|^2 = |th* - th_i|^2 + |y|^2`` (``th* - th_i`` lies in span U_k). So
    (4.20) is the least-distance program ``min |y|  s.t.  lower <= th* + U_n y <= upper``,
    which Lawson and Hanson's LDP algorithm ("Solving Least Squares Problems", 1974,
    ch. 23) solves exactly through one non-negative least-squares problem
    (scipy.optimize.nnls, an active-set method with finite termination); it also
    proves infeasibility, in which case (4.20)'s set misses Theta. About 1 ms at
    p = 44, against 10-30 ms for the interior-point QP, which remains the fallback
    should the LDP answer fail its feasibility check.
    """

    def _solve_exact(self, eig, U, Z, theta_prev, window):
        keep = eig > self.rank_rtol * max(float(eig[-1]), 0.0)
        keep &= eig > (0.0 if window is None else 2.0 * (window * self.excitation_floor) ** 2)
        rank = int(keep.sum())
        Uk, Un = U[:, keep], U[:, ~keep]
        star = theta_prev + Uk @ ((Uk.T @ Z) / eig[keep] - Uk.T @ theta_prev)
        tol = 1e-9 * (1.0 + np.abs(self.upper - self.lower))
        if np.all(star >= self.lower) and np.all(star <= self.upper):
            return SolutionResult.kSolutionFound, star, rank
        if Un.shape[1] == 0:
            return SolutionResult.kInfeasibleConstraints, star, rank
        # LDP: min |y| s.t. Gm y >= h, via NNLS on E = [Gm^T; h^T], f = e_last
        Gm = np.vstack([Un, -Un])
        h = np.concatenate([self.lower - star, star - self.upper])
        E = np.vstack([Gm.T, h[None, :]])
        f = np.zeros(E.shape[0])
        f[-1] = 1.0
        try:
            u, _ = nnls(E, f, maxiter=50 * E.shape[1])
        except RuntimeError:
            return super()._solve_exact(eig, U, Z, theta_prev, window)
        r = E @ u - f
        if abs(r[-1]) < 1e-12:
            return SolutionResult.kInfeasibleConstraints, star, rank
        theta = star + Un @ (-r[:-1] / r[-1])
        if np.all(theta >= self.lower - tol) and np.all(theta <= self.upper + tol):
            return SolutionResult.kSolutionFound, theta, rank
        return super()._solve_exact(eig, U, Z, theta_prev, window)


class EventLog(tuple):
    """The events so far; immutable, so Drake's copies of the state share it (a
    deep copy at every sample would cost more than the identifier itself)."""

    def __deepcopy__(self, memo):
        return self

    def __copy__(self):
        return self


def quadratic_weights(name: str, value, n: int) -> np.ndarray:
    """Diagonal weights of a form on ``E = [e1, e2]`` (2n): 2 numbers ``(w1, w2)`` for
    ``w1 |e1|^2 + w2 |e2|^2``, or 2n positive numbers."""
    arr = np.atleast_1d(np.asarray(value, dtype=float)).ravel()
    if arr.size == 2:
        arr = np.repeat(arr, n)
    if arr.size != 2 * n or not np.all(np.isfinite(arr)) or np.any(arr <= 0):
        raise ArmlabInputError(f"{name} must be 2 or {2 * n} positive finite weights, got "
                               f"{np.asarray(value).tolist()}")
    return arr


@dataclass(frozen=True)
class TriggerSettings:
    """The event trigger (4.8)-(4.10): ``V = E^T diag(V) E``, ``a = E^T diag(a) E``."""

    period: float
    V: np.ndarray
    a: np.ndarray
    a_floor: float


class ChainBalsiIdentifier(LeafSystem):
    """BaLSI with event trigger for an n-DOF arm, sampled; piecewise-constant estimate.

    Input ports: ``state`` ([q, qd], 2n), ``applied_torque`` (n, the torque that acted,
    held over the last sample interval), ``desired`` ([q, qd, qdd]_des, 3n; only the
    trigger uses it). Output port: ``theta_hat`` (p base parameters, physical units;
    discrete state, no feedthrough).

    Args:
        model: :class:`armlab.models.base_regressor.BaseRegressor`.
        theta0: initial base-parameter estimate, inside the box.
        lower, upper: the box ``Theta`` (base parameters).
        sample_period: ``h``, s.
        period: ``T`` of (4.8), s.
        V, a: weights (see :func:`quadratic_weights`).
        a_floor: constant added to the threshold (4.10), >= 0 (module docstring).
        gamma, law, rank_rtol, excitation_floor: of :class:`LeastIncrementUpdater`.
    """

    def __init__(self, model, theta0, lower, upper, sample_period: float, period: float,
                 V=(1.0, 0.1), a=(0.5, 0.05), a_floor: float = 1e-5, gamma: float = 1e6,
                 law: str = "auto", rank_rtol: float = 1e-6, excitation_floor: float = 1e-9):
        super().__init__()
        self.model = model
        n, p = model.n, model.p
        self.n, self.p = n, p
        self.h = positive_float("sample period", sample_period)
        positive_float("T (period)", period)
        if not isinstance(a_floor, (int, float)) or not math.isfinite(a_floor) or a_floor < 0:
            raise ArmlabInputError(f"a_floor must be a finite number >= 0, got {a_floor!r}")
        self.trigger = TriggerSettings(float(period), quadratic_weights("V", V, n),
                                       quadratic_weights("a", a, n), float(a_floor))
        self.lower, self.upper = check_box(lower, upper, p)
        self.theta0 = check_in_box("theta0", theta0, self.lower, self.upper)
        self.scale = np.asarray(model.scale, float)
        self.updater = ClosedFormUpdater(self.scale * self.lower, self.scale * self.upper,
                                             gamma, law, rank_rtol, excitation_floor)
        self.acc = MomentumGram(n, p)
        self._state = self.DeclareVectorInputPort("state", 2 * n)
        self._torque = self.DeclareVectorInputPort("applied_torque", n)
        self._desired = self.DeclareVectorInputPort("desired", 3 * n)
        self._theta = self.DeclareDiscreteState(BasicVector(self.theta0))
        self._acc = self.DeclareDiscreteState(self.acc.size)
        # [tau_i, threshold of (4.10), t0, time of the last sample]
        self._trig = self.DeclareDiscreteState(4)
        self._events = self.DeclareAbstractState(Value[object](EventLog()))
        self.DeclareStateOutputPort("theta_hat", self._theta)
        self.DeclareInitializationUnrestrictedUpdateEvent(self._initialize)
        self.DeclarePeriodicUnrestrictedUpdateEvent(self.h, 0.0, self._sample)

    # --- trigger ------------------------------------------------------------------------
    def _error(self, context) -> np.ndarray:
        return self._state.Eval(context) - self._desired.Eval(context)[:2 * self.n]

    def V(self, E) -> float:
        return float(np.dot(self.trigger.V * E, E))

    def a(self, E) -> float:
        return float(np.dot(self.trigger.a * E, E))

    def _threshold(self, E) -> float:
        return self.V(E) + self.a(E) + self.trigger.a_floor

    # --- events -------------------------------------------------------------------------
    def _rows(self, x):
        n = self.n
        q, v = x[:n], x[n:]
        Phi, D = self.model.momentum_rows(q, v)
        return Phi / self.scale, D / self.scale, self.model.known_torque(q, v)

    def _initialize(self, context, state):
        t0 = context.get_time()
        Phi, D, k = self._rows(self._state.Eval(context))
        state.get_mutable_discrete_state(self._acc).SetFromVector(self.acc.reset(Phi, D, k))
        state.get_mutable_discrete_state(self._trig).SetFromVector(
            [t0, self._threshold(self._error(context)), t0, t0])
        state.get_mutable_abstract_state(self._events).set_value(EventLog())
        return EventStatus.Succeeded()

    def _sample(self, context, state):
        t = context.get_time()
        trig = context.get_discrete_state(self._trig).value()
        h = t - trig[3]
        if h <= 1e-12:
            return
        x = context.get_discrete_state(self._acc).value().copy()
        Phi, D, k = self._rows(self._state.Eval(context))
        self.acc.step(x, h, Phi, D, k, self._torque.Eval(context))
        state.get_mutable_discrete_state(self._acc).SetFromVector(x)
        E = self._error(context)
        reason = None
        if t >= trig[0] + self.trigger.period - 1e-9:
            reason = "period"
        elif self.V(E) >= trig[1]:
            reason = "lyapunov"
        new_trig = [trig[0], trig[1], trig[2], t]
        if reason is not None:
            new_trig[0], new_trig[1] = t, self._threshold(E)
            self._update(context, state, x, reason, E)
        state.get_mutable_discrete_state(self._trig).SetFromVector(new_trig)

    def _update(self, context, state, x, reason, E) -> None:
        start = time.perf_counter()
        G, Z, W = self.acc.gram(x)
        before = context.get_discrete_state(self._theta).value().copy()
        result = self.updater.update(G, Z, self.scale * before, window=W)
        after = result.theta / self.scale
        update_ms = 1e3 * (time.perf_counter() - start)
        state.get_mutable_discrete_state(self._theta).SetFromVector(after)
        record = BalsiEvent(
            time=context.get_time(), reason=reason, theta_before=tuple(before.tolist()),
            theta_after=tuple(after.tolist()), law=result.law, status=result.status,
            update_ms=update_ms, G=(), Z=(), g_eigenvalues=tuple(result.g_eigenvalues.tolist()),
            rank=result.rank, V=self.V(E), threshold_next=self._threshold(E))
        events = context.get_abstract_state(self._events).get_value()
        state.get_mutable_abstract_state(self._events).set_value(EventLog(events + (record,)))

    def gram(self, context) -> tuple[np.ndarray, np.ndarray, float]:
        """``(G, Z, W)`` in scaled coordinates at the last sample (this system's context)."""
        return self.acc.gram(context.get_discrete_state(self._acc).value())

    def events(self, context) -> tuple:
        """The :class:`BalsiEvent` records so far (``G``, ``Z`` left empty: p^2 numbers)."""
        return context.get_abstract_state(self._events).get_value()

    def theta_hat(self, context) -> np.ndarray:
        return context.get_discrete_state(self._theta).value().copy()
