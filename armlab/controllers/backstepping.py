"""Backstepping certainty-equivalence controller (4.26)-(4.41) for the two-link arm.

With ``e1 = q - q_des`` (4.26), ``e2 = qd - qd_des`` (4.27), the virtual control
``e2 = -alpha e1`` (4.32) and ``z = e2 + alpha e1``, the law (4.38) gives
``Vdot = -e1^T alpha e1 - z^T beta z`` (4.39) for ``V = |e1|^2/2 + |z|^2/2`` (4.36).
Expanding ``h`` of (4.35) (``z - alpha e1 = e2``, so ``C qd_des + C e2 = C qd``), (4.38)
is

    u = M(q, th) (qdd_des - (I + beta alpha) e1 - (alpha + beta) e2) + C(q, qd, th) qd + G(q)

which is (4.40)-(4.41) without ``M^-1``: the seed's form multiplies ``M(q, th)`` by
``M(q, th)^-1`` inside ``h``, which is undefined wherever the estimate's mass matrix is
singular; the seed's initial guess makes ``M(q, theta_hat_0)`` singular at q2 = -0.30
and 0.81 rad and indefinite in between (armlab.diagrams.balsi_cases), so armlab uses the
product form,
equal to (4.41) wherever (4.41) is defined. Note the gain is ``I + beta alpha`` as
derived from (4.38); (4.40) prints ``alpha beta``, the same for commuting gains.

With the true parameters the closed loop is ``e1'' = -(I + beta alpha) e1 - (alpha + beta) e1'``.
The gravity coefficients are known (armlab.models.two_link_regressor).
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from armlab.errors import ArmlabInputError
from armlab.models.two_link import coriolis_ch, gravity_vector, mass_matrix


def gain_matrix(name: str, value) -> np.ndarray:
    """A positive scalar (times I) or a symmetric positive-definite 2x2 matrix."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ArmlabInputError(f"{name} must be a number or a 2x2 matrix, got {value!r}") from None
    if arr.ndim == 0:
        arr = float(arr) * np.eye(2)
    if arr.shape != (2, 2):
        raise ArmlabInputError(f"{name} must be a number or a 2x2 matrix, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)) or not np.allclose(arr, arr.T, rtol=0, atol=1e-12) \
            or np.linalg.eigvalsh(arr).min() <= 0:
        raise ArmlabInputError(f"{name} must be symmetric positive definite, got {arr.tolist()}")
    return arr


def backstepping_gains(alpha, beta) -> tuple[np.ndarray, np.ndarray]:
    """``(K1, K2) = (I + beta alpha, alpha + beta)`` of (4.38)/(4.40)."""
    alpha = gain_matrix("alpha", alpha)
    beta = gain_matrix("beta", beta)
    return np.eye(2) + beta @ alpha, alpha + beta


def backstepping_torque(x, desired, theta, b, K1, K2) -> tuple[float, float]:
    """The law (4.41) in product form at state ``x = [q, qd]`` and ``desired = [q, qd, qdd]``."""
    q1, q2, v1, v2 = x
    e11, e12 = q1 - desired[0], q2 - desired[1]
    e21, e22 = v1 - desired[2], v2 - desired[3]
    r1 = desired[4] - K1[0][0] * e11 - K1[0][1] * e12 - K2[0][0] * e21 - K2[0][1] * e22
    r2 = desired[5] - K1[1][0] * e11 - K1[1][1] * e12 - K2[1][0] * e21 - K2[1][1] * e22
    m11, m12, m22 = mass_matrix(q2, theta)
    ch = coriolis_ch(q2, theta)
    g1, g2 = gravity_vector(q1, q2, b)
    # C qd = C_h [-(2 v1 v2 + v2^2), v1^2]
    return (m11 * r1 + m12 * r2 - ch * (2.0 * v1 * v2 + v2 * v2) + g1,
            m12 * r1 + m22 * r2 + ch * v1 * v1 + g2)


class BacksteppingController(LeafSystem):
    """u = kappa(t, theta_hat, x) of (4.41).

    Input ports: ``state`` ([q, qd], 4), ``desired`` ([q, qd, qdd]_des, 6),
    ``theta_hat`` ([a1, a2, a3, a4], 4). Output port: ``torque`` (2).

    Args:
        gravity: known gravity coefficients ``[b1, b2]`` of (4.44).
        alpha, beta: positive-definite gains (scalar or 2x2) of (4.32) and (4.38).
    """

    def __init__(self, gravity, alpha=1.0, beta=1.0):
        super().__init__()
        K1, K2 = backstepping_gains(alpha, beta)
        self._K1 = K1.tolist()
        self._K2 = K2.tolist()
        self._b = tuple(float(v) for v in gravity)
        self.alpha = gain_matrix("alpha", alpha)
        self.beta = gain_matrix("beta", beta)
        self._state = self.DeclareVectorInputPort("state", 4)
        self._desired = self.DeclareVectorInputPort("desired", 6)
        self._theta = self.DeclareVectorInputPort("theta_hat", 4)
        self.DeclareVectorOutputPort("torque", 2, self._calc_torque)

    def _calc_torque(self, context, output: BasicVector) -> None:
        x = self._state.Eval(context)
        d = self._desired.Eval(context)
        th = self._theta.Eval(context)
        output.SetFromVector(np.array(
            backstepping_torque(x.tolist(), d.tolist(), th.tolist(), self._b, self._K1, self._K2)))
