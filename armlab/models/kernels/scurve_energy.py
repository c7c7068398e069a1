"""The energy (2.13)/(2.20) of S-curve motions, fused into one compiled pass.

E_i = sum_{k=0}^{N-1} |tau_i(k) qd_i(k)| dt with the S-curve q_i = A_i tanh(B_i t^C_i)
+ D_i and tau of (2.5): per sample, the S-curve's q, qd, qdd, the RNEA
(:func:`armlab.models.kernels.rnea.rnea_into`, values only), the S1 spring
(:func:`armlab.models.kernels.spring.spring_torque`) and the |tau qd| sum, with no
array of samples ever formed. It is the hot path of every optimizer
(:class:`armlab.optimization.energy.EnergyCost`, the only caller, which checks it
against Drake's ``CalcInverseDynamics`` loop, ``drake_energy``).

Reference: the same sum over :class:`~armlab.models.kernels.rnea.BatchedRNEA`
torques plus :func:`armlab.models.spring.spring_gravity_term` (tests: equal to
round-off, and each trajectory's result bit for bit that of a batch it shares).
"""

from __future__ import annotations

import math

import numpy as np

from armlab.models.kernels.rnea import rnea_into, rnea_workspace
from armlab.models.kernels.spring import spring_torque, spring_vector
from armlab.models.numba_cache import njit


@njit(cache=True)
def _energy_kernel(chain, A, D, B, tc, tc1, tc2, spring, site, dt, per_joint):
    """A, D: (n,) amplitude and offset; B: (m, n) rates; tc, tc1, tc2: (n, N) powers
    t^C, C t^(C-1), C (C-1) t^(C-2); spring: :func:`spring_vector`; site: the joint
    it acts on. per_joint (m, n) receives sum_k |tau_i qd_i| dt."""
    m, n = B.shape
    N = tc.shape[1]
    ws = rnea_workspace(n, 0)
    none = np.empty((0, n))
    q = np.empty(n)
    v = np.empty(n)
    a = np.empty(n)
    tau = np.empty(n)
    acc = np.empty(n)
    for r in range(m):
        for i in range(n):
            acc[i] = 0.0
        for k in range(N):
            for i in range(n):
                Bi = B[r, i]
                u = Bi * tc[i, k]
                ud = Bi * tc1[i, k]
                udd = Bi * tc2[i, k]
                T = math.tanh(u)
                s = 1.0 - T * T
                q[i] = A[i] * T + D[i]
                v[i] = A[i] * s * ud
                a[i] = A[i] * s * (udd - 2.0 * T * ud * ud)
            rnea_into(chain, q, v, a, 0, none, none, none, tau, none, ws)
            if spring[5] > 0.0:
                tau[site] += spring_torque(spring, q[site])
            for i in range(n):
                acc[i] += abs(tau[i] * v[i])
        for i in range(n):
            per_joint[r, i] = dt * acc[i]


def scurve_energy(chain, A, D, B, powers, spring, site: int, dt: float) -> np.ndarray:
    """Per-joint energies (m, n) of m S-curve motions.

    Args:
        chain: :attr:`ChainConstants.packed` (e.g. ``BatchedRNEA(model).chain``).
        A, D: (n,) S-curve amplitude and offset, rad.
        B: (m, n) rates.
        powers: (t^C, C t^(C-1), C (C-1) t^(C-2)), each (n, N).
        spring: S1SpringParams or None; site: the joint it acts on; dt: s.
    """
    B = np.ascontiguousarray(B, dtype=float)
    out = np.empty(B.shape)
    tc, tc1, tc2 = (np.ascontiguousarray(x, dtype=float) for x in powers)
    _energy_kernel(chain, np.ascontiguousarray(A, dtype=float),
                   np.ascontiguousarray(D, dtype=float), B, tc, tc1, tc2,
                   spring_vector(spring), int(site), float(dt), out)
    return out
