"""The tracking law that executes an S-curve on the robot: kappa (3.72) plus integral action.

With e = q_des - q (3.3), the law on the controller's model (the seed's (2.5): links
and S1 spring, no friction, no damping, no payload) is

    tau = M(q) (qdd_des + K_d de + K_p e + K_i z) + C(q, qd) qd + G(q),   dz/dt = e,

computed in one RNEA call, as :class:`armlab.controllers.feedback_linearization.KappaLaw`
computes (3.72) (with K_i = 0, K_p = alpha beta, K_d = alpha + beta it *is* (3.72)).
On an exact model the error obeys e''' + K_d e'' + K_p e' + K_i e = 0; the gains put
its three poles at -a (:meth:`TrackingGains3.of_rate`: K_d = 3a, K_p = 3a^2, K_i = a^3).

Why the integral term (the seed's kappa has none): the plant has what the model has
not, friction, damping and a payload, i.e. a torque d the law does not cancel. kappa
leaves the steady error M^-1 d / (alpha beta); on the light wrist (M_W2 ~ 3e-4 kg m^2)
the URDF damping alone (0.7 N m s/rad at 0.5 rad/s: d = 0.35 N m) makes that ~45 rad
at alpha = beta = 5: no tracking at all, the "executed" motion would not be the one B
describes. The S-curve moves every joint one way (tanh is monotone), so Coulomb
friction is nearly a constant torque during the motion and the viscous one a slow
one: integral action removes the first and follows the second, the standard remedy.

Why 1 kHz (:data:`DEFAULT_PERIOD`) and a = 80 s^-1 (:data:`DEFAULT_RATE`): with no
network in the loop the law runs at a joint servo rate (1 kHz is typical of arm joint
controllers; the 100 Hz of Chapter 3 is Baxter's ROS command rate), and a T_c = 0.08
keeps the sampled loop close to the continuous one. The rate is set by what the
energy needs: with friction (0.5 N m s/rad, 0.3 N m) the executed energy of the
nominal motion is within 1e-4 of the friction-aware model's at a = 80 (the motion is
the one B describes; W2, friction-dominated, lags by 8 mrad), 1.2e-3 at a = 40 and
3 % at a = 20 (``tests/diagrams/test_executed_motion.py`` checks a = 80 and a = 20).
Anti-windup: a joint's integral is frozen while its command is beyond the actuator's
limit (conditional integration).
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

#: Error-dynamics rate a (1/s): the three poles at -a.
DEFAULT_RATE = 80.0
#: Controller period, s (1 kHz).
DEFAULT_PERIOD = 1e-3


@dataclass(frozen=True)
class TrackingGains3:
    """K_p, K_d, K_i of the law (per joint, s^-2, s^-1, s^-3)."""

    kp: np.ndarray
    kd: np.ndarray
    ki: np.ndarray

    @classmethod
    def of_rate(cls, rate: float = DEFAULT_RATE, integral: bool = True,
                n: int = 7) -> "TrackingGains3":
        """Three poles at -rate (integral) or kappa's two at -rate (alpha = beta = rate)."""
        if isinstance(rate, bool) or not isinstance(rate, (int, float)) \
                or not math.isfinite(rate) or rate <= 0:
            raise ArmlabInputError(f"tracking rate must be a finite number > 0 1/s, "
                                   f"got {rate!r}")
        a = float(rate)
        if integral:
            return cls(np.full(n, 3 * a * a), np.full(n, 3 * a), np.full(n, a ** 3))
        return cls(np.full(n, a * a), np.full(n, 2 * a), np.zeros(n))

    def describe(self) -> dict:
        return {"kp": self.kp.tolist(), "kd": self.kd.tolist(), "ki": self.ki.tolist()}


class ComputedTorqueLaw:
    """The law (module docstring) on a model, Pinocchio directly (the reference of the
    compiled executed motion, :mod:`armlab.controllers.tracking_kernels`).

    Args:
        dyn: the controller's :class:`armlab.models.dynamics.ArmDynamics` (one chain);
            its damping, if the options enable it, is *not* used (the controller's model
            is the seed's).
        gains: :class:`TrackingGains3`.
    """

    def __init__(self, dyn, gains: TrackingGains3):
        if not dyn.native_order:
            raise ArmlabInputError("the computed-torque law needs a one-chain model")
        self.dyn, self.gains = dyn, gains
        self._model, self._data = dyn.model, dyn.data
        self._spring = spring_term_function(dyn.spring)
        self._s1 = dyn.spring_indices[0] if dyn.spring_indices else 0

    def __call__(self, q, v, q_des, v_des, a_des, z) -> np.ndarray:
        g = self.gains
        a_ref = a_des + g.kd * (v_des - v) + g.kp * (q_des - q) + g.ki * z
        tau = pin.rnea(self._model, self._data, q, v, a_ref).copy()
        if self._spring is not None:
            tau[self._s1] += self._spring(float(q[self._s1]))
        return tau

    def holding_integral(self, q0, holding_torque) -> np.ndarray:
        """z0 with law(q0, 0, q0, 0, 0, z0) = holding_torque: the loop that held the arm
        at rest at q0 before t = 0 (its integral has absorbed what the model lacks)."""
        g = self.gains
        if not np.any(g.ki):
            return np.zeros(self.dyn.n)
        q0 = np.asarray(q0, float)
        zero = np.zeros(self.dyn.n)
        G = self(q0, zero, q0, zero, zero, zero)
        M = pin.crba(self._model, self._data, q0)
        M = np.triu(M) + np.triu(M, 1).T
        return np.linalg.solve(M, np.asarray(holding_torque, float) - G) / g.ki


class TrackingController(LeafSystem):
    """The law sampled every ``period`` with a zero-order hold, integral in its state.

    At t_k it reads the measured [q; qd] and the desired [q; qd; qdd] at t_k, sends
    tau_k = law(...) until t_{k+1}, then integrates z += e(t_k) period, except on the
    joints whose command is beyond ``limits`` (anti-windup).

    Ports:
        state (input, 2n): measured [q; qd].
        desired (input, 3n).
        commanded_torque (output, n): tau_k, held (before any actuator saturation).

    Args:
        law: :class:`ComputedTorqueLaw`.
        period: s.
        z0: initial integral (see :meth:`ComputedTorqueLaw.holding_integral`).
        initial_torque: tau sent before t = 0 (the holding torque).
        limits: actuator limits for the anti-windup (None: never frozen).
    """

    def __init__(self, law: ComputedTorqueLaw, period: float = DEFAULT_PERIOD, z0=None,
                 initial_torque=None, limits=None):
        super().__init__()
        n = law.dyn.n
        self._law, self._n = law, n
        self._period = positive_float("period", period)
        self._lim = None if limits is None else np.asarray(limits, float)
        z0 = np.zeros(n) if z0 is None else np.asarray(z0, float)
        tau0 = np.zeros(n) if initial_torque is None else np.asarray(initial_torque, float)
        self._state_in = self.DeclareVectorInputPort("state", 2 * n)
        self._desired_in = self.DeclareVectorInputPort("desired", 3 * n)
        self._x = self.DeclareDiscreteState(BasicVector(np.concatenate([tau0, z0])))
        self.DeclareVectorOutputPort("commanded_torque", BasicVector(n), self._calc_tau,
                                     prerequisites_of_calc={self.xd_ticket()})
        self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._update)

    def _calc_tau(self, context, output):
        output.SetFromVector(context.get_discrete_state(self._x).value()[:self._n])

    def _update(self, context, discrete_state):
        n = self._n
        x = self._state_in.Eval(context)
        d = self._desired_in.Eval(context)
        z = context.get_discrete_state(self._x).value()[n:].copy()
        q, v = x[:n], x[n:]
        tau = self._law(q, v, d[:n], d[n:2 * n], d[2 * n:], z)
        e = d[:n] - q
        free = np.ones(n, bool) if self._lim is None else np.abs(tau) <= self._lim
        z[free] += e[free] * self._period
        discrete_state.get_mutable_vector(self._x).SetFromVector(np.concatenate([tau, z]))
