"""Sampled controllers of an n-DOF arm on a base-parameter model: BaLSI's and Slotine-Li's.

Both run every ``period`` s with a zero-order hold (Baxter's 100 Hz), read
``state`` ([q, qd]) and ``desired`` ([q, qd, qdd]_des) and compute the torque from
the base-parameter regressor (armlab.models.base_regressor), ``Y_b beta + known``.

* :class:`CertaintyEquivalenceController`: the law (4.40)-(4.41) in product form with
  the estimate on its ``theta_hat`` input,

      u = M(q, b)(qdd_des - (I + beta alpha) e1 - (alpha + beta) e2) + C(q, qd, b) qd + G(q, b)
        = Y_b(q, qd, a_ref) b + known,

  ``e1 = q - q_des``, ``e2 = qd - qd_des`` (4.26)-(4.27): one joint-torque regressor
  call per period, no ``M^-1`` (the estimate's M need not be invertible).
* :class:`SlotineLiChainController`: the classical adaptive law (the seed's ref. [95],
  armlab.controllers.slotine_li) with ``s = e2 + Lambda e1``,
  ``tau = Y(q, qd, qd_r, qdd_r) b + known - K_D s`` and the estimate advanced once per
  period by Euler, ``b <- b - Ts Gamma Y^T s``, ``Gamma = gamma diag(1/scale^2)`` (the
  gradient in the scaled parameters of armlab.controllers.balsi_chain). ``Y`` is
  ``M a + C(q, qd) w + G`` with the Christoffel C, by polarization.
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from armlab.errors import ArmlabInputError
from armlab.validation import as_vector, positive_float


def diagonal_gain(name: str, value, n: int) -> np.ndarray:
    """A positive scalar or n positive numbers, as an (n,) array."""
    arr = np.atleast_1d(np.asarray(value, dtype=float)).ravel()
    if arr.size == 1:
        arr = np.full(n, float(arr[0]))
    if arr.size != n or not np.all(np.isfinite(arr)) or np.any(arr <= 0):
        raise ArmlabInputError(f"{name} must be one or {n} positive finite numbers, got "
                               f"{np.asarray(value).tolist()}")
    return arr


class CertaintyEquivalenceController(LeafSystem):
    """(4.41) on the base-parameter model, sampled with a zero-order hold.

    Ports: ``state`` (2n), ``desired`` (3n), ``theta_hat`` (p) in; ``torque`` (n, held) out.

    Args:
        model: :class:`armlab.models.base_regressor.BaseRegressor`.
        period: Ts, s.
        alpha, beta: diagonal gains of (4.32)/(4.38) (scalar or n values).
        initial_torque: output before the first update (default zeros).
    """

    def __init__(self, model, period: float, alpha=5.0, beta=5.0, initial_torque=None):
        super().__init__()
        n = model.n
        self.model = model
        self.n = n
        self.period = positive_float("period", period)
        self.alpha = diagonal_gain("alpha", alpha, n)
        self.beta = diagonal_gain("beta", beta, n)
        self.k1 = 1.0 + self.beta * self.alpha
        self.k2 = self.alpha + self.beta
        tau0 = np.zeros(n) if initial_torque is None else as_vector("initial torque",
                                                                    initial_torque, n)
        self._state = self.DeclareVectorInputPort("state", 2 * n)
        self._desired = self.DeclareVectorInputPort("desired", 3 * n)
        self._theta = self.DeclareVectorInputPort("theta_hat", model.p)
        self._tau = self.DeclareDiscreteState(BasicVector(tau0))
        self.DeclareStateOutputPort("torque", self._tau)
        self.DeclarePeriodicDiscreteUpdateEvent(self.period, 0.0, self._update)

    def torque(self, x, d, theta) -> np.ndarray:
        n = self.n
        q, v = x[:n], x[n:]
        a_ref = d[2 * n:] - self.k1 * (q - d[:n]) - self.k2 * (v - d[n:2 * n])
        return self.model.inverse_dynamics(theta, q, v, a_ref)

    def _update(self, context, discrete_state):
        tau = self.torque(self._state.Eval(context), self._desired.Eval(context),
                          self._theta.Eval(context))
        discrete_state.get_mutable_vector(self._tau).SetFromVector(tau)


class SlotineLiChainController(LeafSystem):
    """Slotine-Li on the base-parameter model, sampled; the estimate is discrete state.

    Ports: ``state`` (2n), ``desired`` (3n) in; ``torque`` (n, held), ``theta_hat`` (p) out.

    Args:
        model: :class:`armlab.models.base_regressor.BaseRegressor`.
        period: Ts, s.
        theta0: initial estimate (p).
        lam: ``Lambda`` (scalar or n values), 1/s.
        kd: ``K_D`` (scalar, n values or a symmetric positive-definite n x n matrix),
            N m s/rad.
        gamma: adaptation gain on the scaled parameters (> 0).
    """

    def __init__(self, model, period: float, theta0, lam=5.0, kd=10.0, gamma=1.0,
                 initial_torque=None):
        super().__init__()
        n, p = model.n, model.p
        self.model = model
        self.n = n
        self.period = positive_float("period", period)
        self.lam = diagonal_gain("Lambda", lam, n)
        kd_arr = np.asarray(kd, dtype=float)
        if kd_arr.ndim == 2:
            if kd_arr.shape != (n, n) or not np.all(np.isfinite(kd_arr)) \
                    or not np.allclose(kd_arr, kd_arr.T, rtol=0, atol=1e-12) \
                    or np.linalg.eigvalsh(kd_arr).min() <= 0:
                raise ArmlabInputError(f"K_D must be a symmetric positive-definite {n}x{n} "
                                       "matrix")
            self.kd = kd_arr
        else:
            self.kd = np.diag(diagonal_gain("K_D", kd, n))
        self.gamma = positive_float("Gamma", gamma) / np.asarray(model.scale, float) ** 2
        theta0 = as_vector("theta0", theta0, p)
        tau0 = np.zeros(n) if initial_torque is None else as_vector("initial torque",
                                                                    initial_torque, n)
        self._state = self.DeclareVectorInputPort("state", 2 * n)
        self._desired = self.DeclareVectorInputPort("desired", 3 * n)
        self._tau = self.DeclareDiscreteState(BasicVector(tau0))
        self._theta = self.DeclareDiscreteState(BasicVector(theta0))
        self.DeclareStateOutputPort("torque", self._tau)
        self.DeclareStateOutputPort("theta_hat", self._theta)
        self.DeclarePeriodicDiscreteUpdateEvent(self.period, 0.0, self._update)

    def _update(self, context, discrete_state):
        n = self.n
        x = self._state.Eval(context)
        d = self._desired.Eval(context)
        theta = context.get_discrete_state(self._theta).value()
        q, v = x[:n], x[n:]
        e1, e2 = q - d[:n], v - d[n:2 * n]
        s = e2 + self.lam * e1
        w = d[n:2 * n] - self.lam * e1
        acc = d[2 * n:] - self.lam * e2
        Y = self.model.slotine_li(q, v, w, acc)
        tau = Y @ theta + self.model.known_torque(q, v) - self.kd @ s
        discrete_state.get_mutable_vector(self._tau).SetFromVector(tau)
        discrete_state.get_mutable_vector(self._theta).SetFromVector(
            theta - self.period * self.gamma * (Y.T @ s))
