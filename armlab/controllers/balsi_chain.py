"""BaLSI for an n-DOF arm: sampled momentum data, discrete Z and G, event trigger.

The identity (momentum form, armlab.models.base_regressor): with the base parameters
``beta`` and the applied torque ``tau``,

    A(t) = int_t0^t (tau - known) dr,     B(t) = Phi_b(q(t), qd(t)) - int_t0^t D_b dr,

satisfy ``A(t) - A(s) = (B(t) - B(s)) beta``: (4.11)-(4.13) with the momentum as state.

Discrete time. The applied torque is piecewise constant on a grid of period ``h`` (a
zero-order hold; ``hold_period``, the control period). The identifier samples the
state on that grid (``"trapezoid"``) or at twice its rate (``"simpson"``, the
default). At a sample the ``applied_torque`` port still shows the torque held over
the interval that ends there (Drake evaluates every update of one instant on the
pre-update context), so ``int tau`` is exact. That port is separate from everything
else so that the torque that actually acted can be wired in, e.g. the output of a
delay line. Z and G (4.16)-(4.17) are accumulated interval by interval
(armlab.controllers.momentum_gram): the integrands are smooth inside a hold interval,
where Simpson's rule is accurate to ``O(h^4)``.

Coordinates. The identifier works on ``th = L beta``. ``metric="diagonal"`` (default):
``L = diag(scale)``, N m of joint torque per unit of each base parameter
(armlab.models.base_regressor), so that the least increment ``|th - th_i|`` of
(4.20)/(4.22) and the relative rank test weigh parameters by their effect on the
torque rather than by their units. ``metric="torque"``: ``L^T L`` the full torque
metric, so that ``|th - th_i|`` is the RMS change of the predicted joint torques over
the joint box (no better on the Baxter pick-and-place and S-curve runs).
``metric="joint"``: each joint's torque relative to its own
(armlab.models.physical.joint_metric). ``metric="prior"``: ``L = C^-1`` with
``P0 = C C^T`` a prior covariance of ``beta`` (the ``prior`` argument), so that the
least increment is the prior's Mahalanobis distance and (4.20) returns the
minimum-variance estimate given the resolved directions: the directions the data
leave open move by what the resolved ones imply through the prior's correlations
and keep the prior otherwise (armlab.diagrams.balsi_prior gives why and ``P0``).
Both laws are solved as least-distance programs with the box Theta on ``beta``
(armlab.controllers.balsi_ldp).

The trigger (4.8)-(4.10), checked at the ends of hold intervals: event ``i + 1`` at
the first with ``t >= tau_i + T`` or ``V(E) > V(E(tau_i)) + a(E(tau_i)) + a_floor``
(strictly: at ``E = 0`` with no floor, equality would hold at every sample).
``a_floor >= 0`` is not in the seed (0 gives (4.10) as printed): with a
positive-definite ``a`` and a run that starts on the path (``E = 0``), (4.10) fires at
the first sample, on almost no data; a floor waits until the error caused by the
wrong model has grown to it. The new estimate is on ``theta_hat`` from the next
sample on (one sample of latency: the controller reads it before the identifier's
update of the same instant).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from pydrake.common.value import Value
from pydrake.systems.framework import BasicVector, EventStatus, LeafSystem

from armlab.controllers.balsi import BalsiEvent
from armlab.controllers.balsi_ldp import LdpUpdater, torque_bound
from armlab.controllers.balsi_update import check_box, check_in_box
from armlab.controllers.momentum_gram import MomentumGram
from armlab.errors import ArmlabInputError
from armlab.validation import positive_float


@dataclass(frozen=True)
class ChainBalsiEvent(BalsiEvent):
    """A :class:`BalsiEvent` with the identifier's own bound on its torque prediction
    along the path (module docstring; None without path samples or with the gate
    off; inf when the bound is not below the predicted torque) and whether that
    declares the estimate complete."""

    predicted_bound_rel: float | None = None
    complete: bool = False

    def as_dict(self) -> dict:
        """As :meth:`BalsiEvent.as_dict`; an infinite bound as None (JSON has no inf)."""
        out = super().as_dict()
        b = out["predicted_bound_rel"]
        out["predicted_bound_rel"] = b if b is None or math.isfinite(b) else None
        return out


class EventLog(tuple):
    """The events so far; immutable, so Drake's copies of the state share it (a
    deep copy at every sample would cost more than the identifier itself)."""

    def __deepcopy__(self, memo):
        return self

    def __copy__(self):
        return self


def quadratic_form(name: str, value, n: int) -> np.ndarray:
    """A positive-definite form on ``E = [e1, e2]`` (2n) as a (2n, 2n) matrix ``P``
    (the form is ``E^T P E``): 2 weights ``(w1, w2)`` for ``w1 |e1|^2 + w2 |e2|^2``,
    2n diagonal weights, or a symmetric (2n, 2n) matrix."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ArmlabInputError(f"{name} must be numbers, got {value!r}") from None
    m = 2 * n
    if arr.size == 2:
        P = np.diag(np.repeat(arr.ravel(), n))
    elif arr.size == m:
        P = np.diag(arr.ravel())
    elif arr.size == m * m:
        P = arr.reshape(m, m)
    else:
        raise ArmlabInputError(f"{name} must have 2, {m} or {m * m} entries, got {arr.size}")
    if not np.all(np.isfinite(P)) or not np.allclose(P, P.T, rtol=0, atol=1e-12) \
            or np.linalg.eigvalsh(P).min() <= 0:
        raise ArmlabInputError(f"{name} must be symmetric positive definite and finite")
    return P


def backstepping_form(alpha, n: int) -> np.ndarray:
    """``P`` of the backstepping CLF (4.36), ``V = |e1|^2/2 + |e2 + alpha e1|^2/2``
    (diagonal ``alpha``: scalar or n values)."""
    al = np.broadcast_to(np.asarray(alpha, float), (n,))
    return 0.5 * np.block([[np.diag(1.0 + al * al), np.diag(al)],
                           [np.diag(al), np.eye(n)]])


@dataclass(frozen=True)
class TriggerSettings:
    """The event trigger (4.8)-(4.10): ``V = E^T P_V E``, ``a = E^T P_a E``."""

    period: float
    P_V: np.ndarray
    P_a: np.ndarray
    a_floor: float


def prior_metric(prior, p: int) -> np.ndarray:
    """``L = C^-1`` of a prior covariance ``P0 = C C^T`` (p x p): in ``th = L beta``
    the prior is isotropic."""
    if prior is None:
        raise ArmlabInputError("metric 'prior' needs the prior covariance (prior=...)")
    P0 = np.asarray(prior, float)
    if P0.shape != (p, p) or not np.all(np.isfinite(P0)):
        raise ArmlabInputError(f"the prior covariance must be a finite {p}x{p} matrix, "
                               f"got shape {P0.shape}")
    try:
        C = np.linalg.cholesky(0.5 * (P0 + P0.T))
    except np.linalg.LinAlgError:
        raise ArmlabInputError("the prior covariance must be positive definite") from None
    return np.linalg.inv(C)


def determined(event) -> int | None:
    """How many directions a gated update used (the batch determined them), from the
    event's status; 0 when the batch was too short to judge; None when ungated."""
    status = getattr(event, "status", "")
    if not status.startswith("gated: "):
        return None
    head = status[len("gated: "):]
    return 0 if "equations" in head else int(head.split("/")[0])


class ChainBalsiIdentifier(LeafSystem):
    """BaLSI with event trigger for an n-DOF arm, sampled; piecewise-constant estimate.

    Input ports: ``state`` ([q, qd], 2n), ``applied_torque`` (n, the torque that acted,
    held over each interval of the hold grid), ``desired`` ([q, qd, qdd]_des, 3n; only
    the trigger uses it). Output port: ``theta_hat`` (p base parameters, physical
    units; discrete state, no feedthrough).

    Args:
        model: :class:`armlab.models.base_regressor.BaseRegressor`.
        theta0: initial base-parameter estimate, inside the box.
        lower, upper: the box ``Theta`` (base parameters).
        hold_period: ``h``, the period of the torque's zero-order hold, s.
        period: ``T`` of (4.8), s.
        V, a: the forms ``V(E)``, ``a(E)`` (see :func:`quadratic_form`).
        a_floor: constant added to the threshold (4.10), >= 0 (module docstring).
        gamma, law, rank_rtol, excitation_floor: of
            :class:`armlab.controllers.balsi_update.LeastIncrementUpdater`.
        quadrature: ``"simpson"`` (samples at ``h/2``) or ``"trapezoid"`` (at ``h``).
        metric: ``"diagonal"``, ``"torque"``, ``"joint"`` or ``"prior"`` (module
            docstring).
        gate: ``"residual"`` (default): an update moves the estimate only along the
            directions of G the batch determines so well that the error along them
            cannot grow (bounded by the batch's own residual of the identity), and
            gives none from a batch with no more equations than directions;
            ``"none"``: every direction the rank test resolves
            (armlab.controllers.balsi_ldp).
        path_samples: ``(Q, V, A)`` desired-path states for the completeness bound
            (module docstring); None: no bound.
        complete_rel: the relative bound at or below which an event is complete.
        prior: the prior covariance ``P0`` (p x p, positive definite) of
            ``metric="prior"``.
    """

    def __init__(self, model, theta0, lower, upper, hold_period: float, period: float,
                 V=(1.0, 0.1), a=(1.0, 0.1), a_floor: float = 0.0, gamma: float = 1e6,
                 law: str = "auto", rank_rtol: float = 1e-7, excitation_floor: float = 1e-9,
                 quadrature: str = "simpson", metric: str = "diagonal", gate: str = "residual",
                 path_samples=None, complete_rel: float = 0.01, prior=None):
        super().__init__()
        self.model = model
        n, p = model.n, model.p
        self.n, self.p = n, p
        self.h = positive_float("hold period", hold_period)
        positive_float("T (period)", period)
        if isinstance(a_floor, bool) or not isinstance(a_floor, (int, float)) \
                or not math.isfinite(a_floor) or a_floor < 0:
            raise ArmlabInputError(f"a_floor must be a finite number >= 0, got {a_floor!r}")
        self.trigger = TriggerSettings(float(period), quadratic_form("V", V, n),
                                       quadratic_form("a", a, n), float(a_floor))
        self.lower, self.upper = check_box(lower, upper, p)
        self.theta0 = check_in_box("theta0", theta0, self.lower, self.upper)
        if metric == "torque":
            self.L = np.asarray(model.L, float)
        elif metric == "diagonal":
            self.L = np.diag(np.asarray(model.scale, float))
        elif metric == "joint":
            from armlab.models.physical import joint_metric

            self.L = np.linalg.cholesky(joint_metric(model)).T
        elif metric == "prior":
            self.L = prior_metric(prior, p)
        else:
            raise ArmlabInputError(f"unknown metric {metric!r}; choose from torque, diagonal, "
                                   "joint, prior")
        self.metric = metric
        self.Linv = np.linalg.inv(self.L)
        self.updater = LdpUpdater(self.lower, self.upper, gamma, law, rank_rtol,
                                  excitation_floor, transform=self.Linv, gate=gate)
        self.complete_rel = positive_float("complete_rel", complete_rel)
        self.path_rows = None if path_samples is None else np.concatenate(
            [model.torque(q, v, a) @ self.Linv for q, v, a in zip(*path_samples)])
        self.acc = MomentumGram(n, p, quadrature)
        self.sub = 2 if quadrature == "simpson" else 1
        self._state = self.DeclareVectorInputPort("state", 2 * n)
        self._torque = self.DeclareVectorInputPort("applied_torque", n)
        self._desired = self.DeclareVectorInputPort("desired", 3 * n)
        self._theta = self.DeclareDiscreteState(BasicVector(self.theta0))
        self._acc = self.DeclareDiscreteState(self.acc.size)
        # the midpoint sample (Phi, D, known) awaiting its interval's end
        self._mid = self.DeclareDiscreteState(2 * n * p + n)
        # [tau_i, threshold of (4.10), t0, time of the last interval end]
        self._trig = self.DeclareDiscreteState(4)
        self._events = self.DeclareAbstractState(Value[object](EventLog()))
        self.DeclareStateOutputPort("theta_hat", self._theta)
        self.DeclareInitializationUnrestrictedUpdateEvent(self._initialize)
        self.DeclarePeriodicUnrestrictedUpdateEvent(self.h / self.sub, 0.0, self._sample)

    # --- trigger ------------------------------------------------------------------------
    def _error(self, context) -> np.ndarray:
        return self._state.Eval(context) - self._desired.Eval(context)[:2 * self.n]

    def V(self, E) -> float:
        return float(E @ self.trigger.P_V @ E)

    def a(self, E) -> float:
        return float(E @ self.trigger.P_a @ E)

    def _threshold(self, E) -> float:
        return self.V(E) + self.a(E) + self.trigger.a_floor

    # --- events -------------------------------------------------------------------------
    def rows(self, x):
        """(Phi, D, known torque) of the momentum form at the state x, in the scaled
        parameter coordinates of the accumulator."""
        n = self.n
        q, v = x[:n], x[n:]
        Phi, D = self.model.momentum_rows(q, v)
        return Phi @ self.Linv, D @ self.Linv, self.model.known_torque(q, v)

    def _initialize(self, context, state):
        t0 = context.get_time()
        Phi, D, k = self.rows(self._state.Eval(context))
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
        rows = self.rows(self._state.Eval(context))
        np_ = self.n * self.p
        if self.sub == 2 and h < 0.75 * self.h:          # the midpoint: keep it
            state.get_mutable_discrete_state(self._mid).SetFromVector(
                np.concatenate([rows[0].ravel(), rows[1].ravel(), rows[2]]))
            return
        mid = None
        if self.sub == 2:
            m = context.get_discrete_state(self._mid).value()
            mid = (m[:np_].reshape(self.n, self.p), m[np_:2 * np_].reshape(self.n, self.p),
                   m[2 * np_:])
        x = context.get_discrete_state(self._acc).value().copy()
        self.acc.step(x, h, rows, self._torque.Eval(context), mid)
        state.get_mutable_discrete_state(self._acc).SetFromVector(x)
        E = self._error(context)
        reason = None
        if t >= trig[0] + self.trigger.period - 1e-9:
            reason = "period"
        elif self.V(E) > trig[1]:
            reason = "lyapunov"
        new_trig = [trig[0], trig[1], trig[2], t]
        if reason is not None:
            new_trig[0], new_trig[1] = t, self._threshold(E)
            self._update(context, state, x, reason, E)
        state.get_mutable_discrete_state(self._trig).SetFromVector(new_trig)

    def _update(self, context, state, x, reason, E) -> None:
        start = time.perf_counter()
        G, Z, W = self.acc.gram(x)
        S, m = self.acc.residual(x)
        before = context.get_discrete_state(self._theta).value().copy()
        result = self.updater.update(G, Z, self.internal(before), window=W, S=S, equations=m)
        after = self.Linv @ result.theta
        update_ms = 1e3 * (time.perf_counter() - start)
        state.get_mutable_discrete_state(self._theta).SetFromVector(after)
        bound = self.bound_rel(result.theta)
        record = ChainBalsiEvent(
            time=context.get_time(), reason=reason, theta_before=tuple(before.tolist()),
            theta_after=tuple(after.tolist()), law=result.law, status=result.status,
            update_ms=update_ms, G=(), Z=(), g_eigenvalues=tuple(result.g_eigenvalues.tolist()),
            rank=result.rank, V=self.V(E), threshold_next=self._threshold(E),
            predicted_bound_rel=bound, complete=bound is not None and bound <= self.complete_rel)
        events = context.get_abstract_state(self._events).get_value()
        state.get_mutable_abstract_state(self._events).set_value(EventLog(events + (record,)))

    def bound_rel(self, th) -> float | None:
        """The relative bound on the torque prediction of the estimate ``th`` (internal
        coordinates) the last update left (module docstring); inf when the bound
        exceeds the predicted torque itself."""
        if self.path_rows is None or self.updater.uncertainty is None:
            return None
        B, P = torque_bound(self.path_rows, self.updater.uncertainty, th)
        return B / (P - B) if P > B else math.inf

    def internal(self, beta) -> np.ndarray:
        """The identifier's coordinates ``th = L beta`` of base parameters ``beta``."""
        return self.L @ np.asarray(beta, float)

    def gram(self, context) -> tuple[np.ndarray, np.ndarray, float]:
        """``(G, Z, W)`` in the identifier's coordinates at the last interval end (this
        system's context)."""
        return self.acc.gram(context.get_discrete_state(self._acc).value())

    def accumulator(self, context) -> np.ndarray:
        """The accumulated integrals (the discrete state Z and G are formed from)."""
        return context.get_discrete_state(self._acc).value().copy()

    def events(self, context) -> tuple:
        """The :class:`BalsiEvent` records so far (``G``, ``Z`` left empty: p^2 numbers)."""
        return context.get_abstract_state(self._events).get_value()

    def theta_hat(self, context) -> np.ndarray:
        return context.get_discrete_state(self._theta).value().copy()
