"""The classical Slotine-Li adaptive controller: the baseline the seed argues against.

J.-J. E. Slotine and W. Li, "On the adaptive control of robot manipulators", IJRR 6(3),
1987 (the seed's ref. [95]). With ``e = q - q_des``, ``s = e' + Lambda e``,
``qd_r = qd_des - Lambda e`` and ``qdd_r = qdd_des - Lambda e'``:

    tau = Y(q, qd, qd_r, qdd_r) theta_hat + G(q) - K_D s,
    theta_hat' = -Gamma Y^T s,

where ``Y theta = M(q, theta) qdd_r + C(q, qd, theta) qd_r``
(armlab.models.two_link_regressor). ``V = s^T M s / 2 + theta~^T Gamma^-1 theta~ / 2``
gives ``Vdot = -s^T K_D s`` (skew-symmetry of ``Mdot - 2C``), so ``s -> 0`` and
``e -> 0`` for any initial estimate, but ``theta_hat`` converges to the true value only
under persistent excitation. The estimate evolves continuously (no projection; the
classical law), in contrast with BaLSI's piecewise-constant one.
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from armlab.controllers.backstepping import gain_matrix
from armlab.errors import ArmlabInputError
from armlab.models.two_link import gravity_vector
from armlab.models.two_link_regressor import N_PARAMS, slotine_li_regressor
from armlab.validation import as_vector


def slotine_li_terms(x, desired, theta, b, lam, kd):
    """``(tau, Y, s)`` of the law at one instant (plain arrays)."""
    q1, q2, v1, v2 = x
    e = np.array([q1 - desired[0], q2 - desired[1]])
    ed = np.array([v1 - desired[2], v2 - desired[3]])
    s = ed + lam @ e
    w = np.asarray(desired[2:4]) - lam @ e
    acc = np.asarray(desired[4:6]) - lam @ ed
    Y = slotine_li_regressor(q2, v1, v2, w[0], w[1], acc[0], acc[1])
    tau = Y @ theta + np.array(gravity_vector(q1, q2, b)) - kd @ s
    return tau, Y, s


class SlotineLiController(LeafSystem):
    """Slotine-Li adaptive law with the estimate as continuous state.

    Input ports: ``state`` (4), ``desired`` (6). Output ports: ``torque`` (2),
    ``theta_hat`` (4, the continuous state).

    Args:
        gravity: known gravity coefficients ``[b1, b2]``.
        theta0: initial estimate ``[a1, a2, a3, a4]``.
        lam: ``Lambda`` (positive definite, scalar or 2x2).
        kd: ``K_D`` (positive definite, scalar or 2x2).
        gamma: adaptation gain ``Gamma`` (positive scalar or 4 positive diagonal entries).
    """

    def __init__(self, gravity, theta0, lam=1.0, kd=1.0, gamma=1.0):
        super().__init__()
        self._b = tuple(float(v) for v in gravity)
        self.lam = gain_matrix("Lambda", lam)
        self.kd = gain_matrix("K_D", kd)
        g = np.atleast_1d(np.asarray(gamma, dtype=float))
        if g.size == 1:
            g = np.full(N_PARAMS, float(g[0]))
        g = as_vector("Gamma", g, N_PARAMS)
        if np.any(g <= 0):
            raise ArmlabInputError(f"Gamma must have positive entries, got {g.tolist()}")
        self.gamma = g
        theta0 = as_vector("theta0", theta0, N_PARAMS)
        self._state = self.DeclareVectorInputPort("state", 4)
        self._desired = self.DeclareVectorInputPort("desired", 6)
        self.DeclareContinuousState(BasicVector(theta0))
        self.DeclareVectorOutputPort("torque", 2, self._calc_torque)
        self.DeclareVectorOutputPort("theta_hat", N_PARAMS, self._calc_theta,
                                     prerequisites_of_calc={self.xc_ticket()})

    def _terms(self, context):
        x = self._state.Eval(context)
        d = self._desired.Eval(context)
        th = context.get_continuous_state_vector().CopyToVector()
        return slotine_li_terms(x, d, th, self._b, self.lam, self.kd)

    def _calc_torque(self, context, output: BasicVector) -> None:
        output.SetFromVector(self._terms(context)[0])

    def _calc_theta(self, context, output: BasicVector) -> None:
        output.SetFromVector(context.get_continuous_state_vector().CopyToVector())

    def DoCalcTimeDerivatives(self, context, derivatives) -> None:
        _, Y, s = self._terms(context)
        derivatives.get_mutable_vector().SetFromVector(-self.gamma * (Y.T @ s))
