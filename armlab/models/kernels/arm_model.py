"""f(X, U) of (3.1) compiled: the arm's acceleration under held torques, with the S1
spring and joint damping.

qdd = M(q)^-1 (tau - G_s(q) - D qd - C(q, qd) qd - G_links(q)): the spring's share of G
(:func:`armlab.models.kernels.spring.spring_torque`) and the damping are taken off the
torque, then the articulated-body algorithm (:func:`armlab.models.kernels.aba.aba_into`)
gives the links' forward dynamics. :class:`KernelModel` holds the constants as the
kernels take them; :func:`accel_into` is the evaluation every integrator
(:mod:`armlab.models.kernels.integrators`) calls.

Reference: :class:`armlab.models.kernels.reference.ArmModel` (NumPy around
``pinocchio.aba``), the same operations in the same order (spring first, then
damping), so the two differ only by the ABA's round-off.
"""

from __future__ import annotations

import numpy as np

from armlab.models.kernels.aba import aba_into, aba_workspace
from armlab.models.kernels.chain import ChainConstants
from armlab.models.kernels.spring import spring_site, spring_torque
from armlab.models.numba_cache import njit


class KernelModel:
    """f(X, U) of (3.1) as the kernels take it, read from an
    :class:`armlab.models.dynamics.ArmDynamics` (exact or perturbed) at construction.

    Attributes:
        n: joints.
        chain: :attr:`ChainConstants.packed`.
        extra: (spring vector, spring joint, damping (n,), damping on): the rest of f.
    """

    def __init__(self, dyn):
        n = dyn.n
        self.n = n
        self.chain = ChainConstants.from_model(dyn.model, "the compiled arm model").packed
        self.spring, self.s1 = spring_site(dyn)
        damping = np.asarray(dyn.damping, float) if dyn.options.damping else np.zeros(n)
        self.damping = np.ascontiguousarray(damping)
        self.extra = (self.spring, self.s1, self.damping, bool(dyn.options.damping))

    def accel(self, q, v, tau) -> np.ndarray:
        """qdd (n,) for one state, one call (for tests and scale; steps stay compiled)."""
        out = np.empty(self.n)
        _accel_kernel(self.chain, self.extra, np.ascontiguousarray(q, dtype=float),
                      np.ascontiguousarray(v, dtype=float),
                      np.ascontiguousarray(tau, dtype=float), out)
        return out


@njit(cache=True)
def workspace(n):
    """Everything a step needs besides its inputs: the ABA's work arrays and 16 n-vectors
    (rows 0-7: the integrators' stages; 8-13: the predictor steps'
    (:mod:`armlab.controllers.predictor_kernels`); 15: the net torque of
    :func:`accel_into`)."""
    return aba_workspace(n), np.empty((16, n))


@njit(cache=True)
def accel_into(chain, extra, q, v, tau, out, ws):
    """out = M^-1 (tau - G_s - D v - C v - G_links): f's velocity part.
    The same operations as ``ArmModel.accel`` (spring first, then damping)."""
    spring, s1, damping, has_damping = extra
    aws, vec = ws
    net = vec[15]
    for i in range(q.shape[0]):
        net[i] = tau[i]
    if spring[5] > 0.0:
        net[s1] -= spring_torque(spring, q[s1])
    if has_damping:
        for i in range(q.shape[0]):
            net[i] -= damping[i] * v[i]
    aba_into(chain, q, v, net, out, aws)


@njit(cache=True)
def _accel_kernel(chain, extra, q, v, tau, out):
    accel_into(chain, extra, q, v, tau, out, workspace(q.shape[0]))
