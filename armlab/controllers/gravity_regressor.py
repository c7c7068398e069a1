"""A structured disturbance model: the residual gravity, identified along the path.

Behind a local gravity compensation the torques the remote model lacks are mostly
*gravity*: the robot-side model's error (-F G_links(q)) and an unknown payload
(G_p(q)). Both are linear in the links' masses and first moments,

    d(q) = Y_g(q) theta,   Y_g: the 7 x 28 gravity regressor (mass and m c per link),

and both change with the configuration, which a constant disturbance estimate held
over the 1 s horizon cannot follow (the observer's d^ lags the arm by ~1/w_d + D).
This estimator fits theta to the observer's d^ by recursive least squares and
evaluates Y_g along the *known path* where the torques in flight and the next one
will act, so the predictor and the law see the disturbance of the configuration the
arm will be in, not of the one it was in.

The fit uses the regressor filtered at the observer's disturbance pole
(first order, exp(-w_d Ts)), since d^ is itself the true disturbance seen through
that filter ("filtered regressor", as in adaptive control); the unexplained rest,
r = d^ - Y_f theta, is kept as a constant term. Y_g comes from Pinocchio's joint
torque regressor of the URDF model at zero velocity and acceleration (only the
gravity columns are non-zero there). Not identified: inertia (E-type) errors,
friction, delay errors; the fit absorbs what of them projects onto gravity.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from armlab.errors import ArmlabInputError
from armlab.validation import positive_float

#: Regressor columns of one link's (mass, m c_x, m c_y, m c_z) in Pinocchio's layout.
_GRAVITY_COLUMNS = (0, 1, 2, 3)


def gravity_regressor(dyn, q) -> np.ndarray:
    """Y_g(q), n x 4n: G_links(q) = Y_g(q) [m_i, m_i c_i] (joint order identity)."""
    n = dyn.n
    model = dyn.model
    if abs(model.gravity.linear).max() == 0.0:
        raise ArmlabInputError("the gravity regressor needs a model with gravity")
    Y = pin.computeJointTorqueRegressor(model, model.createData(), np.asarray(q, float),
                                        np.zeros(n), np.zeros(n))
    cols = [10 * i + c for i in range(n) for c in _GRAVITY_COLUMNS]
    return np.array(Y[:, cols])


class PathGravityEstimator:
    """theta^ by RLS on the observer's d^, and d(q) along the path from it.

    Args:
        dyn: an ArmDynamics with gravity (the URDF's kinematics; its inertias unused).
        path: the desired path (``sample(t).q``); Y_g is tabulated on t = j Ts over
            [-horizon, duration + horizon].
        period: Ts.
        horizon_steps: the predictor's horizon N_o^ + N^ (periods).
        filter_rate: the observer's disturbance pole, 1/s (regressor filter).
        prior: std of theta's prior, (kg, kg m), the RLS's initial P = prior^2 I.
    """

    def __init__(self, dyn, path, period: float, horizon_steps: int, filter_rate: float,
                 prior: float = 0.3):
        self.period = positive_float("period", period)
        self.Nt = int(horizon_steps)
        self.n = dyn.n
        self.p = 4 * dyn.n
        self._a = 1.0 - math.exp(-positive_float("filter rate", filter_rate) * self.period)
        self.prior = positive_float("prior", prior)
        self._j0 = self.Nt + 2
        last = int(math.ceil(path.duration / self.period)) + self.Nt + 2
        self._table = np.array([gravity_regressor(dyn, path.sample(j * self.period).q)
                                for j in range(-self._j0, last + 1)])
        self._last = last
        self._dyn = dyn

    # state layout: theta (p), P (p x p), Y_f (n x p)
    def initial_state(self, q0) -> np.ndarray:
        """theta^ = 0, P = prior^2 I, and the filtered regressor at rest at q0 (the arm
        held there before t = 0: the filter is in its steady state)."""
        p, n = self.p, self.n
        return np.concatenate([np.zeros(p), (self.prior ** 2 * np.eye(p)).ravel(),
                               gravity_regressor(self._dyn, q0).ravel()])

    def _split(self, s):
        p, n = self.p, self.n
        return s[:p], s[p:p + p * p].reshape(p, p), s[p + p * p:].reshape(n, p)

    def table(self, t: float) -> np.ndarray:
        """Y_g(q_des(t)) from the table (nearest period)."""
        j = int(round(t / self.period))
        j = min(max(j, -self._j0), self._last)
        return self._table[j + self._j0]

    def update(self, s, dhat, q_hat) -> None:
        """One RLS step on d^ ~ Y_f theta (Y_f the filtered regressor at q^); in place."""
        theta, P, Yf = self._split(s)
        Yf += self._a * (gravity_regressor(self._dyn, q_hat) - Yf)
        S = Yf @ P @ Yf.T + np.eye(self.n)  # unit torque noise (N m) per joint
        K = np.linalg.solve(S, Yf @ P).T
        theta += K @ (dhat - Yf @ theta)
        P -= K @ Yf @ P
        P[:] = 0.5 * (P + P.T)

    def offsets(self, s, dhat, t_meas: float, t_act: float):
        """(slots, at_act): the disturbance on each of the Nt periods from the measured
        instant t_meas on (mid-period configurations of the path), and at t_act, as the
        observer's d^ plus the change of Y_g theta^ since the (filtered) present."""
        theta, _, Yf = self._split(s)
        base = dhat - Yf @ theta  # what the gravity fit does not explain, held
        T = self.period
        slots = np.array([self.table(t_meas + (j + 0.5) * T) @ theta for j in range(self.Nt)])
        return slots + base, self.table(t_act + 0.5 * T) @ theta + base
