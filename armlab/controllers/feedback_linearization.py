"""The feedback-linearizing tracking law kappa of (3.72), exact on the 7-DOF arm.

Errors (3.3)-(3.4): e1 = q_des - q, e2 = de1 + alpha e1, with diagonal positive alpha,
beta (the seed's "positive definite matrices"; armlab takes a scalar or 7 values).
The law (3.72) with h of (3.60),

    tau = M (h + (beta + alpha) e2),
    h = qdd_des - alpha^2 e1 + M^-1 C (qd_des + alpha e1 - e2) + M^-1 G,

makes de2 = -beta e2 (3.73), i.e. the error dynamics (3.74)-(3.75). Since
qd_des + alpha e1 - e2 = qd (the measured velocity), the law is identically

    tau = M (qdd_des + (alpha + beta) de1 + beta alpha e1) + C(q, qd) qd + G(q),

computed here in one Pinocchio RNEA call (plus the S1 spring term of G), which is
exact with the Christoffel C of (2.7)-(2.8) and avoids forming M, C, and M^-1.
:func:`kappa_literal` evaluates (3.60) and (3.72) as printed, with M, the Christoffel
C and G as matrices, and the tests require the two to agree to round-off.

:class:`FeedbackLinearizingController` samples its inputs every Ts (Baxter's 100 Hz)
and holds the torque (zero-order hold); behind a predictor
(:mod:`armlab.controllers.predictor_system`) it acts on P(t) instead of the measured
X(t), which is (3.7): U(t) = kappa(P(t)).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from pydrake.systems.framework import BasicVector, LeafSystem

from armlab.errors import ArmlabInputError
from armlab.models.spring import spring_term_function
from armlab.validation import positive_float

#: Default error-dynamics rates alpha = beta (1/s): the largest integer rate whose
#: sampled-data delay margin (:mod:`armlab.controllers.delay_margin`) stays >= 0.1 s
#: at every configuration of the desired path (README, "The controller").
DEFAULT_ALPHA = 5.0
DEFAULT_BETA = 5.0


@dataclass(frozen=True)
class TrackingGains:
    """Diagonal alpha, beta of (3.4) and (3.72), 1/s, one entry per joint."""

    alpha: np.ndarray
    beta: np.ndarray

    @classmethod
    def of(cls, alpha=DEFAULT_ALPHA, beta=DEFAULT_BETA, n: int = 7) -> "TrackingGains":
        def vec(name, x):
            arr = np.broadcast_to(np.asarray(x, dtype=float), (n,)).copy() \
                if np.ndim(x) == 0 else np.asarray(x, dtype=float)
            if arr.shape != (n,) or not np.all(np.isfinite(arr)) or np.any(arr <= 0):
                raise ArmlabInputError(f"{name} must be positive and finite ({n} values or "
                                       f"one), got {x!r}")
            return arr
        return cls(vec("alpha", alpha), vec("beta", beta))

    @property
    def kp(self) -> np.ndarray:
        """beta alpha: the stiffness of the error dynamics."""
        return self.alpha * self.beta

    @property
    def kd(self) -> np.ndarray:
        """alpha + beta: the damping of the error dynamics."""
        return self.alpha + self.beta

    def describe(self) -> dict:
        return {"alpha": self.alpha.tolist(), "beta": self.beta.tolist()}


def error_states(q, v, q_des, v_des, alpha):
    """(e1, e2) of (3.3)-(3.4)."""
    e1 = q_des - q
    return e1, (v_des - v) + alpha * e1


class KappaLaw:
    """kappa of (3.72) on a model, fast: one RNEA call, Pinocchio used directly.

    Args:
        dyn: :class:`armlab.models.dynamics.ArmDynamics` (one arm, Pinocchio order equal
            to armlab's); the controller's model, which may differ from the plant's.
        gains: :class:`TrackingGains`.
    """

    def __init__(self, dyn, gains: TrackingGains):
        if not dyn.native_order:
            raise ArmlabInputError("the fast kappa needs a one-chain model (joint order "
                                   "identity)")
        self.dyn = dyn
        self.gains = gains
        self._model, self._data = dyn.model, dyn.data
        self._spring = spring_term_function(dyn.spring)
        self._s1 = dyn.spring_indices[0] if dyn.spring_indices else 0
        self._damping = dyn.damping if dyn.options.damping else None
        self._kp, self._kd = gains.kp, gains.kd

    def __call__(self, q, v, q_des, v_des, a_des) -> np.ndarray:
        a_ref = a_des + self._kd * (v_des - v) + self._kp * (q_des - q)
        tau = pin.rnea(self._model, self._data, q, v, a_ref).copy()
        if self._spring is not None:
            tau[self._s1] += self._spring(float(q[self._s1]))
        if self._damping is not None:
            tau += self._damping * v
        return tau


class HeldKappaLaw:
    """kappa (3.72) for a torque held over one period against a continuous damping.

    A local loop at the robot damps continuously (b qd(t)) while the remote torque is
    held on [t_k + D, t_k + D + Ts). Compensating the damping at the velocity at the
    start of the hold leaves b (qd_mean - qd) ~ b a_ref Ts / 2 uncancelled every
    period: c Ts / 2 = 10 % of the inertial torque at a damping rate c = 20 1/s, a
    disturbance the low gains the delay allows cannot reject. This law compensates the
    mean velocity of the hold interval when the arm accelerates at a_ref:

        tau = kappa(q, qd, ...) + b a_ref Ts / 2.

    Args:
        law: the :class:`KappaLaw` on the model (its diagonal damping b is in it).
        period: Ts, s.
    """

    def __init__(self, law: KappaLaw, period: float):
        self._law = law
        self.dyn = law.dyn
        self.gains = law.gains
        self._half = 0.5 * positive_float("period", period)
        self._b = law.dyn.damping if law.dyn.options.damping else None

    def __call__(self, q, v, q_des, v_des, a_des) -> np.ndarray:
        tau = self._law(q, v, q_des, v_des, a_des)
        if self._b is not None:
            g = self.gains
            a_ref = a_des + g.kd * (v_des - v) + g.kp * (q_des - q)
            tau = tau + self._half * self._b * a_ref
        return tau


def kappa_literal(dyn, gains: TrackingGains, q, v, q_des, v_des, a_des) -> np.ndarray:
    """(3.72) as printed: M (h + (beta + alpha) e2) with h of (3.60), matrices formed."""
    alpha, beta = np.diag(gains.alpha), np.diag(gains.beta)
    e1, e2 = error_states(q, v, q_des, v_des, gains.alpha)
    M = dyn.mass_matrix(q)
    C = dyn.coriolis_matrix(q, v)
    G = dyn.gravity(q)
    Minv = np.linalg.inv(M)
    h = a_des - alpha @ alpha @ e1 + Minv @ C @ (v_des + alpha @ e1 - e2) + Minv @ G
    tau = M @ (h + (beta + alpha) @ e2)
    if dyn.options.damping:
        tau = tau + dyn.damping * v
    return tau


def kappa_command(law, x, desired, disturbance=None) -> np.ndarray:
    """tau_k = kappa(x, desired) [- d^]: the torque of (3.7) the controller holds over
    one period (:class:`FeedbackLinearizingController` and the compiled loop of
    :mod:`armlab.simulation.delay_kernel` both compute it here).

    Args:
        law: a :class:`KappaLaw` or :class:`HeldKappaLaw`.
        x: the [q; qd] the law acts on (the prediction P(t_k) of (3.7), or X(t_k)).
        desired: [q_des; qd_des; qdd_des] at the time the torque will act.
        disturbance: the estimated torque to subtract (None: none).
    """
    n = x.size // 2
    d = desired
    tau = law(x[:n], x[n:], d[:n], d[n:2 * n], d[2 * n:])
    if disturbance is not None:
        tau = tau - disturbance
    return tau


class FeedbackLinearizingController(LeafSystem):
    """kappa (3.72) sampled every ``period`` with a zero-order hold.

    Every period, at t_k, it reads the state to act on (the measured X(t_k), or the
    prediction P(t_k) of a :class:`armlab.controllers.predictor_system.PredictorSystem`
    upstream, which is (3.7): U(t) = kappa(P(t))) and the desired sample (q_des, qd_des,
    qdd_des), and holds tau_k = kappa(...) until t_{k+1}. Behind a predictor, connect
    ``desired`` to a source that runs D ahead (:class:`DesiredTrajectorySource` with
    ``preview = D``): the torque computed at t acts at t + D, on the predicted state,
    against the desired path at t + D.

    Ports:
        state (input, 2n): the [q; qd] the law acts on.
        desired (input, 3n): [q_des; qd_des; qdd_des] at the time the torque will act.
        disturbance (input, n; with ``disturbance=True``): an estimated torque the arm
            feels besides the model's, subtracted from kappa (a disturbance observer).
        theta_hat (input, p; with ``law_of``): the estimated base parameters.
        commanded_torque (output, n): tau_k, held.

    Args:
        law: :class:`KappaLaw` (the controller's model and gains), or
            :class:`HeldKappaLaw`.
        period: Ts, s.
        initial_torque: what the controller is taken to have sent before t = 0 (the
            contents of the delay line; default zeros).
        disturbance: declare the ``disturbance`` input.
        law_of: ``beta -> law`` on the model of base parameters ``beta`` (adaptive,
            12); declares a ``theta_hat`` input (``parameters`` wide) whose estimate
            the law of each update is built on.
        parameters: the number of base parameters.
    """

    def __init__(self, law, period: float, initial_torque=None, disturbance: bool = False,
                 law_of=None, parameters: int = 0):
        super().__init__()
        self._law = law
        self._law_of, self._laws = law_of, {}
        self._period = positive_float("period", period)
        n = law.dyn.n
        tau0 = np.zeros(n) if initial_torque is None else np.asarray(initial_torque, float)
        self._state_in = self.DeclareVectorInputPort("state", 2 * n)
        self._desired_in = self.DeclareVectorInputPort("desired", 3 * n)
        self._dist_in = self.DeclareVectorInputPort("disturbance", n) if disturbance else None
        self._theta_in = (self.DeclareVectorInputPort("theta_hat", int(parameters))
                          if law_of is not None else None)
        self._tau = self.DeclareDiscreteState(BasicVector(tau0))
        self.DeclareStateOutputPort("commanded_torque", self._tau)
        self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._update)
        self._n = n

    @property
    def period(self) -> float:
        return self._period

    @property
    def law(self):
        return self._law

    def _law_at(self, context):
        """The law on the model of the estimate on ``theta_hat`` (cached per estimate)."""
        if self._theta_in is None:
            return self._law
        theta = self._theta_in.Eval(context)
        key = theta.tobytes()
        if key not in self._laws:
            self._laws[key] = self._law_of(theta.copy())
        return self._laws[key]

    def _update(self, context, discrete_state):
        dist = None if self._dist_in is None else self._dist_in.Eval(context)
        tau = kappa_command(self._law_at(context), self._state_in.Eval(context),
                            self._desired_in.Eval(context), dist)
        discrete_state.get_mutable_vector(self._tau).SetFromVector(tau)


class DesiredTrajectorySource(LeafSystem):
    """[q_des; qd_des; qdd_des] at t + ``preview`` (the path of Assumption 1).

    With ``preview = D`` the torque computed at t is aimed at the desired state at
    t + D, when it will act; ``preview = 0`` is the plain (uncompensated) law.
    """

    def __init__(self, path, preview: float = 0.0):
        super().__init__()
        if not isinstance(preview, (int, float)) or not math.isfinite(preview) or preview < 0:
            raise ArmlabInputError(f"preview must be a finite number >= 0 s, got {preview!r}")
        self._path = path
        self._preview = float(preview)
        n = path.start.size
        self.DeclareVectorOutputPort("desired", BasicVector(3 * n), self._calc,
                                     prerequisites_of_calc={self.time_ticket()})

    def _calc(self, context, output):
        output.SetFromVector(desired_vector(self._path, context.get_time() + self._preview))


def desired_vector(path, t: float) -> np.ndarray:
    """[q_des; qd_des; qdd_des] of ``path`` at ``t`` (what :class:`DesiredTrajectorySource`
    outputs, and the compiled loop sends ahead for the impedance baseline)."""
    s = path.sample(t)
    return np.concatenate([s.q, s.v, s.a])
