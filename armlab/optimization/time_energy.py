"""Time-energy optimization (2.63)-(2.64): TE(B) = E(B) + gamma t_f(B), no B bounds.

Two models of the operation time t_f:

* ``fit``: the seed's fitted law (2.64), t_f = 2.3572 m^-0.3043 exp(-3.3883 m^0.6957),
  m = min_i B_i;
* ``settle``: from the trajectory itself, the time after which every joint stays
  within ``tol`` of its end point (analytic: t_i = (atanh(1 - tol/|A_i|)/B_i)^(1/C_i),
  t_f = max_i t_i). Default tol = 0.5 deg, about 1 % of the shortest joint travel
  (E1, 45.0 deg).

E is summed over max(8 s, t_f) (the motion's whole energy; after it settles the power
is ~0). "No bounds" (Sec. 2.6): the box B_n in [1, 20000] (B in [1e-4, 2]) is only a
numerical guard, and a result on it is flagged. The optimum is found by ES (as the
seed) and by SNOPT (multi-start) as the reference
(:func:`armlab.experiments.energy_time.optimize_time_energy`).
"""

from __future__ import annotations

import math

import numpy as np

from armlab.errors import ArmlabInputError
from armlab.optimization.energy import EnergyCost

FIT = (2.3572, -0.3043, -3.3883, 0.6957)
GUARD = (1.0, 20000.0)  # normalized units
DEFAULT_TOL_DEG = 0.5
TF_MODELS = ("fit", "settle")


def tf_fit(B):
    """(2.64) and its gradient in B (nonzero at the smallest B only)."""
    B = np.asarray(B, dtype=float)
    i = int(np.argmin(B))
    c, p, q, r = FIT
    m = B[i]
    tf = c * m ** p * math.exp(q * m ** r)
    g = np.zeros(B.size)
    g[i] = tf * (p / m + q * r * m ** (r - 1.0))
    return tf, g


def tf_settle(traj, B, tol_rad):
    """Settling time of the slowest joint and its gradient in B."""
    B = np.asarray(B, dtype=float)
    t = traj.settle_time(tol_rad, B)
    i = int(np.argmax(t))
    g = np.zeros(B.size)
    g[i] = -t[i] / (traj.C[i] * B[i])
    return float(t[i]), g


class TimeEnergy:
    """TE(B) = E(B) + gamma t_f(B) of (2.63) for one t_f model."""

    def __init__(self, cost, gamma: float = 5.0, tf_model: str = "fit",
                 tol_deg: float = DEFAULT_TOL_DEG):
        if not (isinstance(gamma, (int, float)) and math.isfinite(gamma) and gamma >= 0):
            raise ArmlabInputError(f"gamma must be a finite number >= 0, got {gamma!r}")
        if tf_model not in TF_MODELS:
            raise ArmlabInputError(f"unknown t_f model {tf_model!r}: choose fit or settle")
        self.cost, self.gamma, self.tf_model = cost, float(gamma), tf_model
        self.tol_rad = math.radians(tol_deg)
        self._costs = {cost.N: cost}
        self.evaluations = 0

    def tf(self, B):
        if self.tf_model == "fit":
            return tf_fit(B)
        return tf_settle(self.cost.trajectory, B, self.tol_rad)

    def cost_for(self, tf):

        base = self.cost
        N = max(base.N, int(math.ceil(tf / base.dt - 1e-9)))
        if N not in self._costs:
            self._costs[N] = EnergyCost(base.options, base.trajectory, N, base.dt, base.arm)
        return self._costs[N]

    def parts(self, B):
        tf, _ = self.tf(B)
        E = self.cost_for(tf).energy(B, bounded=False)
        return E, tf

    def value(self, B) -> float:
        self.evaluations += 1
        E, tf = self.parts(B)
        return E + self.gamma * tf

    def value_and_gradient(self, B):
        self.evaluations += 1
        tf, gtf = self.tf(B)
        E, gE = self.cost_for(tf).gradient(B, bounded=False)
        return E + self.gamma * tf, gE + self.gamma * gtf
