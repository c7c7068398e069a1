"""Predictor feedback that corrects itself from what the measurements reveal (issue 11).

The seed's predictor (3.7)-(3.8) rolls the model out from the measured X(t_k) over the
torques in flight. Everything it does not know (a model error, a payload, friction,
noise on the differenced velocities) it integrates open loop over D. This controller
keeps the roll-out but feeds it a *corrected* initial state and a *disturbance torque*
estimated from the measurements:

    measured at t_k: y_k = q(s_k) (+ noise, quantization), s_k = t_k - D_o
    observer:        (q^, v^, d^) at s_k, from y_k and the torque applied on [s_{k-1}, s_k)
    prediction:      P_k = roll-out of the model from (q^, v^) over D_o + D under the
                     torques in flight plus d^ (held constant over the horizon)
    law:             u_k = kappa(P_k, q_des(t_k + D)) - d^

The observer (``correction="observer"``) is an extended-state (disturbance) observer,
the standard way to reject unknown constant torques in motion control (Ohnishi's DOB;
Han's ESO; with a predictor: the "disturbance observer + predictor" of e.g.
Sanz, Garcia, Albertos, Automatica 2016, "Enhanced disturbance rejection for a
predictor-based control of LTI systems with input delay"). Per joint it is the
current-estimator form of a triple integrator in (q, qd, a_d):

    prior:  (q-, v-) = one period of the model (RK4) from (q^, v^) under u_applied + d^
    innov:  nu = y_k - q-
    update: q^ = q- + l1 nu,  v^ = v- + l2 nu,  d^ = d^ + M(q^) l3 nu,

with (l1, l2, l3) placing the three poles of the linearized error dynamics at
exp(-w_o Ts) (:func:`observer_gains`). It uses the angles only, never the
differenced velocities, so it also filters the measurement noise, and its
disturbance estimate absorbs whatever constant torque the model lacks (payload,
robot-side gravity-model error, friction bias).

``correction="integral"`` is the simpler alternative the issue names: the state is
the measured X(t_k) as in the seed, and d^ integrates the prediction error, the
measured q against the prediction made for that instant one horizon earlier
(d^ += k_i Ts M(q) (y_k - P_q made for s_k)). ``"none"`` is the plain roll-out
from the measured state (the seed's predictor, on this controller's model).
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from armlab.errors import ArmlabInputError
from armlab.validation import positive_float, positive_int

CORRECTIONS = ("none", "observer", "integral")


def observer_gains(rate: float, period: float, disturbance_rate: float | None = None
                   ) -> np.ndarray:
    """(l1, l2, l3) of the current-estimator triple-integrator observer.

    Error dynamics e+ = (I - L C) A e with A the exact discretization of
    q'' = a_d, a_d' = 0 over Ts and C = [1, 0, 0]; Ackermann's formula on (A, C A)
    places two eigenvalues at z = exp(-rate Ts) and the third at
    exp(-disturbance_rate Ts) (default: ``rate``). l2 is in 1/s, l3 in 1/s^2.

    A slower disturbance pole is what makes the observer tolerate a wrong assumed
    delay: with D^ != D it attributes u_{k-N} - u_{k-N^} ~ (D - D^) du/dt to the
    disturbance, and d^ feeds that back into u; the loop through d^ has a gain of
    about disturbance_rate * |D - D^| (:mod:`armlab.controllers.predictor_analysis`).
    """
    rate, T = positive_float("observer rate", rate), positive_float("period", period)
    rd = rate if disturbance_rate is None else positive_float("disturbance rate",
                                                               disturbance_rate)
    A = np.array([[1.0, T, 0.5 * T * T], [0.0, 1.0, T], [0.0, 0.0, 1.0]])
    C = np.array([[1.0, 0.0, 0.0]])
    I3 = np.eye(3)
    p, pd = math.exp(-rate * T), math.exp(-rd * T)
    phi = (A - p * I3) @ (A - p * I3) @ (A - pd * I3)
    O = np.vstack([C @ A, C @ A @ A, C @ A @ A @ A])
    return phi @ np.linalg.solve(O, np.array([0.0, 0.0, 1.0]))


class RobustPredictorController(LeafSystem):
    """kappa on a corrected prediction, minus the estimated disturbance, every Ts.

    Ports:
        state (input, 2n): the measured [q; qd] (D_o late when there is an output delay).
        desired (input, 3n): [q_des; qd_des; qdd_des] at t + D^ (when the torque acts).
        commanded_torque (output, n): u_k, held.
        prediction (output, 2n): P_k, held.
        estimate (output, 2n): the corrected state the roll-out starts from, held.
        disturbance_estimate (output, n): d^_k, N m, held.

    Args:
        law: :class:`armlab.controllers.feedback_linearization.KappaLaw` on ``law.dyn``,
            the remote model (the arm behind the local loop, or the bare arm).
        period: Ts, s.
        horizon_steps: N_o^ + N^, the periods the roll-out spans (>= 1).
        correction: one of :data:`CORRECTIONS`.
        observer_rate: w_o, 1/s (``"observer"``); disturbance_rate: its third pole
            (default w_o; :func:`observer_gains`).
        integral_gain: k_i, 1/s^2 (d^ += k_i Ts M (y - P_q made for now); ``"integral"``).
        initial_torque: the controller's record of what it sent before t = 0.
        initial_state: X(0) (at rest), where the observer starts.
        method, substeps: the roll-out's scheme (:mod:`armlab.controllers.predictor`).
    """

    def __init__(self, law, period: float, horizon_steps: int, correction: str = "observer",
                 observer_rate: float = 10.0, integral_gain: float = 0.5,
                 disturbance_rate: float | None = None, initial_torque=None,
                 initial_state=None, method: str = "heun2", substeps: int = 1):
        super().__init__()
        from armlab.controllers.predictor_kernels import METHOD_CODES, KernelModel

        if correction not in CORRECTIONS:
            raise ArmlabInputError(f"unknown correction {correction!r}; choose from "
                                   f"{', '.join(CORRECTIONS)}")
        if method not in METHOD_CODES:
            raise ArmlabInputError(f"unknown integration method {method!r}; choose from "
                                   f"{', '.join(METHOD_CODES)}")
        self._law = law
        self._dyn = law.dyn
        n = self._dyn.n
        self._n = n
        self._period = positive_float("period", period)
        self._Nt = positive_int("predictor horizon (periods)", horizon_steps)
        self._correction = correction
        self._sub = positive_int("substeps", substeps)
        self._code = METHOD_CODES[method]
        self._obs = METHOD_CODES["rk4"]  # one period, accurate on the damped modes
        self._kernel = KernelModel(self._dyn)
        self._l = observer_gains(observer_rate, self._period, disturbance_rate) \
            if correction == "observer" else np.zeros(3)
        self._ki = positive_float("integral gain", integral_gain) if correction == "integral" \
            else 0.0
        self._describe = {"correction": correction, "horizon_steps": self._Nt,
                          "method": method, "substeps": self._sub,
                          "observer_rate_1_s": float(observer_rate) if correction == "observer"
                          else None,
                          "disturbance_rate_1_s": (float(disturbance_rate or observer_rate)
                                                   if correction == "observer" else None),
                          "integral_gain": self._ki if correction == "integral" else None}
        tau0 = np.zeros(n) if initial_torque is None else np.asarray(initial_torque, float)
        x0 = np.zeros(2 * n) if initial_state is None else np.asarray(initial_state, float)
        L = self._Nt + 1  # u_{k-1-Nt} acted over the last measurement interval
        self._state_in = self.DeclareVectorInputPort("state", 2 * n)
        self._desired_in = self.DeclareVectorInputPort("desired", 3 * n)
        self._tau = self.DeclareDiscreteState(BasicVector(tau0))
        self._pred = self.DeclareDiscreteState(BasicVector(x0))
        self._est = self.DeclareDiscreteState(BasicVector(x0))
        self._dhat = self.DeclareDiscreteState(BasicVector(np.zeros(n)))
        self._buf = self.DeclareDiscreteState(BasicVector(np.tile(tau0, L)))
        # predicted q for the last Nt instants, oldest first (integral correction)
        self._ring = self.DeclareDiscreteState(BasicVector(np.tile(x0[:n], self._Nt)))
        self.DeclareStateOutputPort("commanded_torque", self._tau)
        self.DeclareStateOutputPort("prediction", self._pred)
        self.DeclareStateOutputPort("estimate", self._est)
        self.DeclareStateOutputPort("disturbance_estimate", self._dhat)
        self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._update)
        self._warm_up(x0, tau0)

    def describe(self) -> dict:
        return dict(self._describe)

    @property
    def period(self) -> float:
        return self._period

    def _warm_up(self, x0, tau0):
        from armlab.controllers.predictor_kernels import period_kernel, rollout_kernel

        n = self._n
        q, v = x0[:n].copy(), x0[n:].copy()
        period_kernel(self._kernel.chain, self._kernel.extra, self._obs, q, v, tau0.copy(),
                      self._period, 1)
        out = np.empty(2 * n)
        rollout_kernel(self._kernel.chain, self._kernel.extra, self._code, x0.copy(),
                       np.tile(tau0, (self._Nt, 1)), self._period, self._sub, out)

    def step(self, x_meas, desired, tau_hist, est, dhat, ring):
        """One control step on plain arrays (the LeafSystem's update, testable alone).

        ``tau_hist`` (L n, oldest first), ``est`` (2n), ``dhat`` (n), ``ring`` (Nt n)
        are updated in place; returns (u_k, P_k).
        """
        from armlab.controllers.predictor_kernels import period_kernel, rollout_kernel

        n, T, k = self._n, self._period, self._kernel
        hist = tau_hist.reshape(-1, n)
        y = np.asarray(x_meas, float)
        if self._correction == "observer":
            q, v = est[:n].copy(), est[n:].copy()
            period_kernel(k.chain, k.extra, self._obs, q, v, hist[0] + dhat, T, 1)
            nu = y[:n] - q
            l1, l2, l3 = self._l
            q += l1 * nu
            v += l2 * nu
            dhat += self._dyn.mass_matrix(q) @ (l3 * nu)
            est[:n], est[n:] = q, v
        else:
            est[:] = y
            if self._correction == "integral":
                rq = ring.reshape(self._Nt, n)
                err = y[:n] - rq[0]  # the prediction made one horizon ago for this instant
                dhat += (self._ki * T) * (self._dyn.mass_matrix(y[:n]) @ err)
        inputs = hist[1:] + dhat
        p = np.empty(2 * n)
        rollout_kernel(k.chain, k.extra, self._code, est.copy(), inputs, T, self._sub, p)
        d = desired
        u = self._law(p[:n], p[n:], d[:n], d[n:2 * n], d[2 * n:]) - dhat
        hist[:-1] = hist[1:]
        hist[-1] = u
        if self._correction == "integral":
            rq = ring.reshape(self._Nt, n)
            rq[:-1] = rq[1:]
            rq[-1] = p[:n]
        return u, p

    def _update(self, context, discrete_state):
        x = self._state_in.Eval(context)
        d = self._desired_in.Eval(context)
        get = context.get_discrete_state
        hist = get(self._buf).get_value().copy()
        est = get(self._est).get_value().copy()
        dhat = get(self._dhat).get_value().copy()
        ring = get(self._ring).get_value().copy()
        u, p = self.step(x, d, hist, est, dhat, ring)
        out = discrete_state.get_mutable_vector
        out(self._tau).SetFromVector(u)
        out(self._pred).SetFromVector(p)
        out(self._est).SetFromVector(est)
        out(self._dhat).SetFromVector(dhat)
        out(self._buf).SetFromVector(hist)
        out(self._ring).SetFromVector(ring)


class HeldKappaLaw:
    """kappa (3.72) for a torque held over one period against a continuous damping.

    The local loop damps with b qd(t) continuously while the remote torque is held on
    [t_k + D, t_k + D + Ts). Compensating b P_v, the velocity at the start of the hold,
    leaves b (qd_mean - P_v) ~ b a_ref Ts / 2 uncancelled every period: with b = c M
    that is c Ts / 2 = 10 % of the inertial torque at c = 20 1/s, a disturbance the
    low gains that the delay allows cannot reject. This law compensates the mean
    velocity of the hold interval when the arm accelerates at a_ref:

        tau = M a_ref + C v + b (v + a_ref Ts / 2)  (+ G, as the model has it).
    """

    def __init__(self, law, period: float):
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
