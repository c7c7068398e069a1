"""The Python references of the compiled kernels: NumPy around Pinocchio, one per kernel.

=======================================  ===============================================
compiled (:mod:`armlab.models.kernels`)  reference
=======================================  ===============================================
``rnea.BatchedRNEA`` (values)            :func:`rnea` (``pinocchio.rnea``)
``rnea.BatchedRNEA.with_tangents``       :func:`rnea_tangents` (``computeRNEADerivatives``)
``aba.CompiledABA``                      :func:`aba` (``pinocchio.aba``)
``spring.spring_torque`` / ``_dq``       ``armlab.models.spring.spring_gravity_term`` /
                                         ``spring_gravity_term_dq`` (NumPy)
``arm_model.KernelModel``                :class:`ArmModel` (f(X, U) of (3.1))
``integrators.integrate_period_into``    :func:`integrate_period`
``integrators.heun_two_periods_into``    :func:`heun_two_periods`
``integrators.rollout_into``             :func:`rollout`
=======================================  ===============================================

The references are what the tests hold the kernels to (round-off), and the
predictor's ``backend="python"``. They take any serial arm Pinocchio reads, prismatic
joints included, and need no compiler.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from armlab.errors import ArmlabInputError
from armlab.models.spring import spring_term_function

#: Integration methods over held torques, by name (``"heun2"`` spans two periods: for
#: roll-outs only).
METHODS = ("euler", "symplectic_euler", "heun", "midpoint", "rk4", "heun2")


# -- inverse and forward dynamics of the links (2.5) ---------------------------------
def rnea(model, data, q, v, a) -> np.ndarray:
    """tau (M, n) of ``pinocchio.rnea`` for samples q, v, a of shape (M, n)."""
    return np.array([pin.rnea(model, data, qk, vk, ak) for qk, vk, ak in zip(q, v, a)])


def rnea_tangents(model, data, q, v, a, dq, dv, da) -> np.ndarray:
    """d tau (M, T, n) along the lane directions dq, dv, da (M, T, n), from
    ``computeRNEADerivatives`` (dtau/dq dq + dtau/dqd dqd + M dqdd)."""
    out = np.empty(np.shape(dq))
    for k in range(len(q)):
        Jq, Jv, Ma = pin.computeRNEADerivatives(model, data, q[k], v[k], a[k])
        Ma = np.triu(Ma) + np.triu(Ma, 1).T  # Pinocchio fills the upper triangle
        out[k] = dq[k] @ Jq.T + dv[k] @ Jv.T + da[k] @ Ma.T
    return out


def aba(model, data, q, v, tau) -> np.ndarray:
    """qdd (M, n) of ``pinocchio.aba`` for samples of shape (M, n)."""
    return np.array([pin.aba(model, data, qk, vk, tk) for qk, vk, tk in zip(q, v, tau)])


# -- f(X, U) of (3.1) ------------------------------------------------------------------
class ArmModel:
    """f(X, U) of (3.1) for one arm, the fast way in Python: Pinocchio's ABA with the S1
    spring's share of G (a scalar closure) and the damping taken off the torque.

    Args:
        dyn: :class:`armlab.models.dynamics.ArmDynamics` of one chain.
    """

    def __init__(self, dyn):
        if not dyn.native_order:
            raise ArmlabInputError("the predictor needs a one-chain model (joint order "
                                   "identity)")
        self.dyn = dyn
        self.n = dyn.n
        self._model, self._data = dyn.model, dyn.data
        self._spring = spring_term_function(dyn.spring)
        self._s1 = dyn.spring_indices[0] if dyn.spring_indices else 0
        self._damping = dyn.damping if dyn.options.damping else None

    def accel(self, q, v, tau) -> np.ndarray:
        """qdd = M^-1 (tau - C qd - G) (+ damping), a fresh array."""
        if self._spring is not None or self._damping is not None:
            tau = tau.copy()
            if self._spring is not None:
                tau[self._s1] -= self._spring(float(q[self._s1]))
            if self._damping is not None:
                tau -= self._damping * v
        return pin.aba(self._model, self._data, q, v, tau)

    def rollout_heun2(self, q, v, seq, h: float):
        """:func:`heun_two_periods` over pairs of ``seq`` (even length), inlined: the
        hot loop of the default roll-out, about one model evaluation per period."""
        if self._damping is not None:
            for j in range(0, seq.shape[0], 2):
                q, v = heun_two_periods(self, q, v, seq[j], seq[j + 1], h)
            return q, v
        aba_, model, data = pin.aba, self._model, self._data
        spring, s1 = self._spring, self._s1
        two_h, c1, c2 = 2.0 * h, 1.5 * h * h, 0.5 * h * h
        net = np.array(seq, dtype=float)  # torques less the spring, filled in as we go
        rows = iter(net)
        for ta, tb in zip(rows, rows):
            if spring is not None:
                ta[s1] -= spring(float(q[s1]))
            a1 = aba_(model, data, q, v, ta)
            qe = q + two_h * v
            if spring is not None:
                tb[s1] -= spring(float(qe[s1]))
            a2 = aba_(model, data, qe, v + two_h * a1, tb)
            q = qe + c1 * a1 + c2 * a2
            v = v + h * (a1 + a2)
        return q, v


# -- integrators over held torques -----------------------------------------------------
def integrate_period(model: ArmModel, q, v, tau, h: float, substeps: int, method: str):
    """(q, v) after ``substeps`` steps of ``method`` of size h / substeps, tau held."""
    dt = h / substeps
    acc = model.accel
    if method == "symplectic_euler":
        for _ in range(substeps):
            v = v + dt * acc(q, v, tau)
            q = q + dt * v
    elif method == "euler":
        for _ in range(substeps):
            a = acc(q, v, tau)
            q = q + dt * v
            v = v + dt * a
    elif method == "heun":
        half = 0.5 * dt
        for _ in range(substeps):
            a1 = acc(q, v, tau)
            v1 = v + dt * a1
            a2 = acc(q + dt * v, v1, tau)
            q = q + half * (v + v1)
            v = v + half * (a1 + a2)
    elif method == "midpoint":
        half = 0.5 * dt
        for _ in range(substeps):
            a1 = acc(q, v, tau)
            vm = v + half * a1
            a2 = acc(q + half * v, vm, tau)
            q = q + dt * vm
            v = v + dt * a2
    elif method == "rk4":
        half, sixth = 0.5 * dt, dt / 6.0
        for _ in range(substeps):
            k1v = acc(q, v, tau)
            v2 = v + half * k1v
            k2v = acc(q + half * v, v2, tau)
            v3 = v + half * k2v
            k3v = acc(q + half * v2, v3, tau)
            v4 = v + dt * k3v
            k4v = acc(q + dt * v3, v4, tau)
            q = q + sixth * (v + 2.0 * (v2 + v3) + v4)
            v = v + sixth * (k1v + 2.0 * (k2v + k3v) + k4v)
    elif method == "heun2":
        raise ArmlabInputError("heun2 spans two periods: it is a roll-out method only")
    else:
        raise ArmlabInputError(f"unknown integration method {method!r}; choose from {METHODS}")
    return q, v


def heun_two_periods(model: ArmModel, q, v, tau_a, tau_b, h: float):
    """One two-stage step over two periods, each stage with the torque held in its
    own period (a ZOH-aware explicit trapezoid):

        a1 = a(q, v, tau_a),  a2 = a(q + 2h v, v + 2h a1, tau_b),
        v+ = v + h (a1 + a2),  q+ = q + 2h v + h^2 (1.5 a1 + 0.5 a2).

    The exact solution is v + h (A_a + A_b) + O(h^2) and
    q + 2h v + h^2 (1.5 A_a + 0.5 A_b) + O(h^3) (tau_a acts on q for longer), with A
    the accelerations at the start under each torque: the position update is exact to
    third order and the velocity update to O(h^3) + O(h^2 |dv a| |A_b - A_a|), so the
    scheme is second order and stays so when the torques jump (noise), at half the
    model evaluations of Heun per period.
    """
    a1 = model.accel(q, v, tau_a)
    two_h = 2.0 * h
    a2 = model.accel(q + two_h * v, v + two_h * a1, tau_b)
    hh = h * h
    return q + two_h * v + (1.5 * hh) * a1 + (0.5 * hh) * a2, v + h * (a1 + a2)


def rollout(model: ArmModel, x, inputs, h: float, substeps: int, method: str) -> np.ndarray:
    """X after the torque sequence ``inputs`` (N, n), each held for one period h, from
    x (2n,): ``substeps`` steps of ``method`` per period. With ``"heun2"`` each period
    is split into ``substeps`` sub-periods under its torque and pairs of sub-periods make
    one step; an odd one left over takes one Heun step."""
    n = model.n
    q, v = x[:n].copy(), x[n:].copy()
    if method == "heun2":
        dt = h / substeps
        seq = np.repeat(inputs, substeps, axis=0) if substeps > 1 else inputs
        even = seq.shape[0] - seq.shape[0] % 2
        q, v = model.rollout_heun2(q, v, seq[:even], dt)
        if even < seq.shape[0]:
            q, v = integrate_period(model, q, v, seq[-1], dt, 1, "heun")
        return np.concatenate([q, v])
    for tau in inputs:
        q, v = integrate_period(model, q, v, tau, h, substeps, method)
    return np.concatenate([q, v])
