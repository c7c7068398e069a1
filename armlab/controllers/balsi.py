"""Batch Least-Squares Identifier (BaLSI) with the event trigger (4.8)-(4.10).

The identity. For the two-link arm, ``p = M(q) qd = Phi(q, qd) theta`` and
``pdot = tau + C^T qd - G = tau - G + Psi(q, qd) theta`` (momentum form, no joint
accelerations; armlab.models.two_link_regressor). With

    A(t) = int_t0^t (tau - G(q)) dr,      B(t) = Phi(q(t), qd(t)) - int_t0^t Psi dr,

``p(t, s) = A(t) - A(s)`` and ``q(t, s) = B(t) - B(s)`` satisfy ``p(t, s) = q(t, s) theta``
exactly: (4.11)-(4.13) with the momentum in place of the state.

Incremental Z and G. The double integrals (4.16)-(4.17) over ``[t0, tau]^2`` reduce to
single ones, for any constant shift ``c`` of ``B`` and ``A``:

    G(tau) = 2 W int (B - c_B)^T (B - c_B) dt - 2 S_B^T S_B,     S_B = int (B - c_B) dt,
    Z(tau) = 2 W int (B - c_B)^T (A - c_A) dt - 2 S_B^T S_A,     S_A = int (A - c_A) dt,

with ``W = tau - t0``. The integrals are continuous states of this system (40 numbers),
integrated by the simulator alongside the plant with its error control: O(1) work per
step, no history kept, no re-integration at an event. At each event the shift moves to
the current mean of B and A (an O(1) algebraic re-centring, after which ``S_B = S_A = 0``),
so the subtraction above never cancels large numbers as the window grows.

The trigger. Between events the estimate is constant (4.7). Event ``i + 1`` happens at
``min(tau_i + T, r_i)`` (4.8), ``r_i`` the first time after ``tau_i`` at which
``V(x(t))`` reaches ``V(x(tau_i)) + a(x(tau_i))`` (4.10): two Drake witness functions,
isolated by the simulator to its accuracy. At an event the update law
(armlab.controllers.balsi_update) runs once and everything about it is recorded in the
``events`` abstract state.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from pydrake.common.value import Value
from pydrake.systems.framework import (
    EventStatus,
    LeafSystem,
    UnrestrictedUpdateEvent,
    WitnessFunctionDirection,
)

from armlab.controllers.balsi_update import (
    LeastIncrementUpdater,
    check_box,
    check_in_box,
)
from armlab.errors import ArmlabInputError
from armlab.models.two_link import gravity_vector
from armlab.models.two_link_regressor import (
    N_PARAMS,
    momentum_and_coriolis_rows,
    momentum_regressor,
)

N_ERR = 4      # E = [e1 (2), e2 (2)]
_NB = 2 * N_PARAMS
# continuous-state layout
_J = slice(0, _NB)                                  # int Psi
_A = slice(_NB, _NB + 2)                            # int (tau - G)
_SB = slice(_NB + 2, 2 * _NB + 2)                   # int (B - c_B)
_SA = slice(2 * _NB + 2, 2 * _NB + 4)               # int (A - c_A)
_SBB = slice(2 * _NB + 4, 2 * _NB + 4 + N_PARAMS**2)
_SBA = slice(2 * _NB + 4 + N_PARAMS**2, 2 * _NB + 4 + N_PARAMS**2 + N_PARAMS)
N_ACC = _SBA.stop


def error_form(name: str, value, half: bool) -> np.ndarray:
    """A positive-definite quadratic form on ``E = [e1, e2]`` as a 4x4 matrix ``P``.

    ``value`` is two weights ``(w1, w2)`` meaning ``w1 |e1|^2 + w2 |e2|^2`` (times 1/2
    when ``half``: the seed writes ``V = (|e1|^2 + 2.5 |e2|^2)/2``), four diagonal
    weights, or a symmetric 4x4 matrix (16 numbers, row-major) meaning ``E^T P E``
    (``E^T P E / 2`` when ``half``). Returns ``P`` with the form equal to ``E^T P E``.
    """
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ArmlabInputError(f"{name} must be numbers, got {value!r}") from None
    arr = arr.ravel()
    if arr.size == 2:
        P = np.diag([arr[0], arr[0], arr[1], arr[1]])
    elif arr.size == 4:
        P = np.diag(arr)
    elif arr.size == 16:
        P = arr.reshape(4, 4)
    else:
        raise ArmlabInputError(
            f"{name} must have 2 weights, 4 diagonal weights or 16 matrix entries, got {arr.size}")
    if not np.all(np.isfinite(P)):
        raise ArmlabInputError(f"{name} must be finite, got {arr.tolist()}")
    if not np.allclose(P, P.T, rtol=0, atol=1e-12):
        raise ArmlabInputError(f"{name} must be symmetric, got {arr.tolist()}")
    if np.linalg.eigvalsh(P).min() <= 0:
        raise ArmlabInputError(f"{name} must be positive definite, got {arr.tolist()}")
    return 0.5 * P if half else P


def gram_from_accumulators(acc, W: float) -> tuple[np.ndarray, np.ndarray]:
    """``(G, Z)`` of (4.16)-(4.17) from the accumulator vector at window length ``W``."""
    S_B = acc[_SB].reshape(2, N_PARAMS)
    S_A = acc[_SA]
    S_BB = acc[_SBB].reshape(N_PARAMS, N_PARAMS)
    G = 2.0 * (W * S_BB - S_B.T @ S_B)
    Z = 2.0 * (W * acc[_SBA] - S_B.T @ S_A)
    return 0.5 * (G + G.T), Z


def recenter(acc, centers, W: float) -> tuple[np.ndarray, np.ndarray]:
    """Move the shifts ``c_B, c_A`` to the current means of B and A; G and Z unchanged.

    Returns new ``(acc, centers)``; afterwards ``S_B = S_A = 0`` and
    ``int (B - c)^T (B - c) = int (B - c_old)^T (B - c_old) - S_B^T S_B / W``.
    """
    acc = np.array(acc, dtype=float)
    c = np.array(centers, dtype=float)
    S_B = acc[_SB].reshape(2, N_PARAMS)
    S_A = acc[_SA]
    acc[_SBB] = (acc[_SBB].reshape(N_PARAMS, N_PARAMS) - S_B.T @ S_B / W).ravel()
    acc[_SBA] = acc[_SBA] - S_B.T @ S_A / W
    c[:_NB] += acc[_SB] / W
    c[_NB:] += S_A / W
    acc[_SB] = 0.0
    acc[_SA] = 0.0
    return acc, c


@dataclass(frozen=True)
class BalsiEvent:
    """One event ``tau_{i+1}``: why it fired and what the update did."""

    time: float
    reason: str                 # "lyapunov" (r_i) or "period" (tau_i + T)
    theta_before: tuple
    theta_after: tuple
    law: str                    # "4.20", "4.22" or "hold"
    status: str
    update_ms: float            # Z, G and the QP
    G: tuple                    # row-major
    Z: tuple
    g_eigenvalues: tuple
    rank: int                   # eigen-directions (4.20) resolved
    V: float                    # V(x(tau)) at the event
    threshold_next: float       # V(x(tau)) + a(x(tau)) for the next r

    def as_dict(self) -> dict:
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in self.__dict__.items()}


class BalsiIdentifier(LeafSystem):
    """BaLSI with event trigger; outputs a piecewise-constant estimate.

    Input ports: ``state`` ([q, qd], 4), ``torque`` (applied, 2), ``desired``
    ([q, qd, qdd]_des, 6). Output port: ``theta_hat`` (4; discrete state, no
    feedthrough, so it can feed the controller that produces ``torque``).

    Args:
        gravity: known gravity coefficients ``[b1, b2]``.
        theta0: initial estimate, inside ``Theta``.
        lower, upper: the box ``Theta``.
        period: ``T`` of (4.8), s (> 0).
        V: positive-definite 4x4 ``P_V`` with ``V(E) = E^T P_V E`` (see :func:`error_form`).
        a: positive-definite 4x4 ``P_a`` with ``a(E) = E^T P_a E``.
        gamma, law, rank_rtol: of :class:`LeastIncrementUpdater`.
    """

    def __init__(self, gravity, theta0, lower, upper, period: float, V, a,
                 gamma: float = 1.0, law: str = "auto", rank_rtol: float = 1e-6):
        super().__init__()
        if not isinstance(period, (int, float)) or not math.isfinite(period) or period <= 0:
            raise ArmlabInputError(f"T (period) must be a positive finite number of s, got {period!r}")
        self.lower, self.upper = check_box(lower, upper, N_PARAMS)
        self.theta0 = check_in_box("theta0", theta0, self.lower, self.upper)
        self.period = float(period)
        self.P_V = error_form("V", V, half=False)
        self.P_a = error_form("a", a, half=False)
        self.updater = LeastIncrementUpdater(self.lower, self.upper, gamma, law, rank_rtol)
        self._b = tuple(float(v) for v in gravity)

        self._state = self.DeclareVectorInputPort("state", 4)
        self._torque = self.DeclareVectorInputPort("torque", 2)
        self._desired = self.DeclareVectorInputPort("desired", 6)
        self.DeclareContinuousState(N_ACC)
        self._theta = self.DeclareDiscreteState(self.theta0)
        # [tau_i, V(x(tau_i)) + a(x(tau_i)), t0]
        self._trigger = self.DeclareDiscreteState(3)
        # shifts c_B (8) and c_A (2)
        self._centers = self.DeclareDiscreteState(_NB + 2)
        self._events = self.DeclareAbstractState(Value[object](()))
        self.DeclareStateOutputPort("theta_hat", self._theta)
        self.DeclareInitializationUnrestrictedUpdateEvent(self._initialize)
        self._witnesses = [
            self.MakeWitnessFunction(
                "BaLSI period T", WitnessFunctionDirection.kPositiveThenNonPositive,
                self._w_period, UnrestrictedUpdateEvent(self._on_period)),
            self.MakeWitnessFunction(
                "BaLSI Lyapunov trigger (4.10)", WitnessFunctionDirection.kPositiveThenNonPositive,
                self._w_lyapunov, UnrestrictedUpdateEvent(self._on_lyapunov)),
        ]

    # --- trigger -------------------------------------------------------------------------
    def _error(self, context) -> np.ndarray:
        return self._state.Eval(context) - self._desired.Eval(context)[:4]

    def V(self, E) -> float:
        return float(E @ self.P_V @ E)

    def a(self, E) -> float:
        return float(E @ self.P_a @ E)

    def DoGetWitnessFunctions(self, context):
        return self._witnesses

    def _w_period(self, context) -> float:
        return context.get_discrete_state(self._trigger).GetAtIndex(0) + self.period \
            - context.get_time()

    def _w_lyapunov(self, context) -> float:
        return context.get_discrete_state(self._trigger).GetAtIndex(1) - self.V(self._error(context))

    # --- accumulators ---------------------------------------------------------------------
    def DoCalcTimeDerivatives(self, context, derivatives) -> None:
        acc = context.get_continuous_state_vector().CopyToVector()
        q1, q2, v1, v2 = self._state.Eval(context).tolist()
        u1, u2 = self._torque.Eval(context).tolist()
        c = context.get_discrete_state(self._centers).value()
        g1, g2 = gravity_vector(q1, q2, self._b)
        rows = momentum_and_coriolis_rows(q2, v1, v2)          # Phi (8), Psi (8)
        B = (rows[:_NB] - acc[_J] - c[:_NB]).reshape(2, N_PARAMS)
        Ac = acc[_A] - c[_NB:]
        derivatives.get_mutable_vector().SetFromVector(np.concatenate(
            (rows[_NB:], (u1 - g1, u2 - g2), B.ravel(), Ac, (B.T @ B).ravel(), B.T @ Ac)))

    def gram(self, context) -> tuple[np.ndarray, np.ndarray]:
        """``(G, Z)`` of (4.16)-(4.17) over ``[t0, t]`` at the context's time."""
        W = context.get_time() - context.get_discrete_state(self._trigger).GetAtIndex(2)
        return gram_from_accumulators(context.get_continuous_state_vector().CopyToVector(), W)

    # --- events ---------------------------------------------------------------------------
    def _initialize(self, context, state):
        t0 = context.get_time()
        E = self._error(context)
        q1, q2, v1, v2 = self._state.Eval(context)
        state.get_mutable_discrete_state(self._trigger).SetFromVector(
            [t0, self.V(E) + self.a(E), t0])
        c = np.zeros(_NB + 2)
        c[:_NB] = momentum_regressor(q2, v1, v2).ravel()   # B(t0), so B - c_B starts at 0
        state.get_mutable_discrete_state(self._centers).SetFromVector(c)
        state.get_mutable_continuous_state().get_mutable_vector().SetFromVector(np.zeros(N_ACC))
        state.get_mutable_abstract_state(self._events).set_value(())
        return EventStatus.Succeeded()

    def _on_period(self, context, event, state) -> None:
        self._update(context, state, "period")

    def _on_lyapunov(self, context, event, state) -> None:
        self._update(context, state, "lyapunov")

    def _update(self, context, state, reason: str) -> None:
        start = time.perf_counter()
        t = context.get_time()
        t0 = context.get_discrete_state(self._trigger).GetAtIndex(2)
        W = t - t0
        acc = context.get_continuous_state_vector().CopyToVector()
        theta_prev = context.get_discrete_state(self._theta).value().copy()
        if W <= 0.0:
            return
        G, Z = gram_from_accumulators(acc, W)
        result = self.updater.update(G, Z, theta_prev, window=W)
        update_ms = 1e3 * (time.perf_counter() - start)
        E = self._error(context)
        v_now = self.V(E)
        threshold = v_now + self.a(E)
        acc, c = recenter(acc, context.get_discrete_state(self._centers).value(), W)
        state.get_mutable_continuous_state().get_mutable_vector().SetFromVector(acc)
        state.get_mutable_discrete_state(self._centers).SetFromVector(c)
        state.get_mutable_discrete_state(self._theta).SetFromVector(result.theta)
        state.get_mutable_discrete_state(self._trigger).SetFromVector([t, threshold, t0])
        record = BalsiEvent(
            time=t, reason=reason, theta_before=tuple(theta_prev.tolist()),
            theta_after=tuple(result.theta.tolist()), law=result.law, status=result.status,
            update_ms=update_ms, G=tuple(G.ravel().tolist()), Z=tuple(Z.tolist()),
            g_eigenvalues=tuple(result.g_eigenvalues.tolist()), rank=result.rank, V=v_now,
            threshold_next=threshold)
        events = context.get_abstract_state(self._events).get_value()
        state.get_mutable_abstract_state(self._events).set_value(events + (record,))

    def events(self, context) -> tuple:
        """The :class:`BalsiEvent` records so far (``context``: this system's context)."""
        return context.get_abstract_state(self._events).get_value()

    def theta_hat(self, context) -> np.ndarray:
        return context.get_discrete_state(self._theta).value().copy()
