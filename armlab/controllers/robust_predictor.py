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


def observer_gains(rate: float, period: float, disturbance_rate: float | None = None,
                   order: int = 1) -> np.ndarray:
    """Gains of the current-estimator observer of q'' = a_d with a disturbance model
    of ``order`` 1 (a_d constant: gains l1, l2, l3) or 2 (a_d ramps: l1 ... l4).

    The per-period map is the one the controller implements: q and v advance under the
    disturbance held at its mid-interval value (a_d + j_d Ts / 2 for order 2), then
    e+ = (I - L C) A e with C = [1, 0, ...]; Ackermann's formula on (A, C A) places two
    eigenvalues at exp(-rate Ts) and the disturbance ones at exp(-disturbance_rate Ts)
    (default ``rate``). l2 is in 1/s, l3 in 1/s^2, l4 in 1/s^3.

    A slower disturbance pole is what makes the observer tolerate a wrong assumed
    delay: with D^ != D it attributes u_{k-N} - u_{k-N^} ~ (D - D^) du/dt to the
    disturbance, and d^ feeds that back into u; the loop through d^ has a gain of
    about disturbance_rate * |D - D^| (:mod:`armlab.controllers.predictor_analysis`).
    """
    rate, T = positive_float("observer rate", rate), positive_float("period", period)
    rd = rate if disturbance_rate is None else positive_float("disturbance rate",
                                                               disturbance_rate)
    if order not in (1, 2):
        raise ArmlabInputError(f"disturbance model order must be 1 or 2, got {order!r}")
    m = 2 + order
    A = np.eye(m)
    A[0, 1], A[0, 2], A[1, 2] = T, 0.5 * T * T, T
    if order == 2:
        A[0, 3], A[1, 3], A[2, 3] = 0.25 * T ** 3, 0.5 * T * T, T
    C = np.zeros((1, m))
    C[0, 0] = 1.0
    I = np.eye(m)
    p, pd = math.exp(-rate * T), math.exp(-rd * T)
    phi = (A - p * I) @ (A - p * I)
    for _ in range(order):
        phi = phi @ (A - pd * I)
    O = np.vstack([C @ np.linalg.matrix_power(A, j + 1) for j in range(m)])
    e = np.zeros(m)
    e[-1] = 1.0
    return phi @ np.linalg.solve(O, e)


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
        observer_rate: w_o, 1/s (``"observer"``); disturbance_rate: its disturbance
            poles (default w_o; :func:`observer_gains`); disturbance_order: 1 (constant
            disturbance) or 2 (ramp: estimated rate, extrapolated over the horizon).
        integral_gain: k_i, 1/s^2 (d^ += k_i Ts M (y - P_q made for now); ``"integral"``).
        initial_disturbance: d^(0), N m (default 0); the builder starts it at the part
            of the held torque its model cannot explain (the arm at rest under it).
        initial_torque: the controller's record of what it sent before t = 0.
        initial_state: X(0) (at rest), where the observer starts.
        damping_rate: c of an inertia-shaped local damping -c M qd that the model
            includes (:mod:`armlab.controllers.robust_kernels`), 1/s.
        method, substeps: the roll-out's scheme (heun2, ``substeps`` per period).
        regressor: a :class:`armlab.controllers.gravity_regressor.PathGravityEstimator`
            (the disturbance's configuration dependence), or None.
        output_steps: N_o^ (when the regressor needs the measured instant).
    """

    def __init__(self, law, period: float, horizon_steps: int, correction: str = "observer",
                 observer_rate: float = 10.0, integral_gain: float = 0.5,
                 disturbance_rate: float | None = None, disturbance_order: int = 1,
                 damping_rate: float = 0.0, initial_disturbance=None,
                 initial_torque=None, initial_state=None, method: str = "heun2",
                 substeps: int = 1, regressor=None, output_steps: int = 0):
        super().__init__()
        from armlab.controllers.predictor_kernels import KernelModel

        if correction not in CORRECTIONS:
            raise ArmlabInputError(f"unknown correction {correction!r}; choose from "
                                   f"{', '.join(CORRECTIONS)}")
        if method != "heun2":
            raise ArmlabInputError(f"the robust predictor rolls out with heun2, got {method!r}")
        if isinstance(damping_rate, bool) or not isinstance(damping_rate, (int, float)) \
                or not math.isfinite(damping_rate) or damping_rate < 0:
            raise ArmlabInputError(f"damping rate must be a finite number >= 0 1/s, got "
                                   f"{damping_rate!r}")
        self._rate = float(damping_rate)
        self._law = law
        self._dyn = law.dyn
        n = self._dyn.n
        self._n = n
        self._period = positive_float("period", period)
        self._Nt = positive_int("predictor horizon (periods)", horizon_steps)
        self._correction = correction
        self._sub = positive_int("substeps", substeps)
        self._kernel = KernelModel(self._dyn)
        self._order = int(disturbance_order)
        self._l = observer_gains(observer_rate, self._period, disturbance_rate, self._order) \
            if correction == "observer" else np.zeros(4)
        self._ki = positive_float("integral gain", integral_gain) if correction == "integral" \
            else 0.0
        self._describe = {"correction": correction, "horizon_steps": self._Nt,
                          "damping_rate_1_s": self._rate,
                          "method": method, "substeps": self._sub,
                          "observer_rate_1_s": float(observer_rate) if correction == "observer"
                          else None,
                          "disturbance_rate_1_s": (float(disturbance_rate or observer_rate)
                                                   if correction == "observer" else None),
                          "disturbance_order": self._order,
                          "gravity_regressor": regressor is not None,
                          "integral_gain": self._ki if correction == "integral" else None}
        tau0 = np.zeros(n) if initial_torque is None else np.asarray(initial_torque, float)
        x0 = np.zeros(2 * n) if initial_state is None else np.asarray(initial_state, float)
        L = self._Nt + 1  # u_{k-1-Nt} acted over the last measurement interval
        self._state_in = self.DeclareVectorInputPort("state", 2 * n)
        self._desired_in = self.DeclareVectorInputPort("desired", 3 * n)
        self._tau = self.DeclareDiscreteState(BasicVector(tau0))
        self._pred = self.DeclareDiscreteState(BasicVector(x0))
        self._est = self.DeclareDiscreteState(BasicVector(x0))
        d0 = np.zeros(n) if initial_disturbance is None else \
            np.asarray(initial_disturbance, float)
        if d0.shape != (n,) or not np.all(np.isfinite(d0)):
            raise ArmlabInputError(f"initial disturbance must be {n} finite torques, got "
                                   f"{initial_disturbance!r}")
        self._dhat = self.DeclareDiscreteState(BasicVector(d0))
        self._ddot = self.DeclareDiscreteState(BasicVector(np.zeros(n)))  # its rate (order 2)
        self._buf = self.DeclareDiscreteState(BasicVector(np.tile(tau0, L)))
        # predicted q for the last Nt instants, oldest first (integral correction)
        self._ring = self.DeclareDiscreteState(BasicVector(np.tile(x0[:n], self._Nt)))
        self._reg = regressor
        self._No = int(output_steps)
        if regressor is not None:
            if correction != "observer":
                raise ArmlabInputError("the gravity regressor works on the observer's d^")
            self._regs = self.DeclareDiscreteState(BasicVector(regressor.initial_state(x0[:n])))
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
        from armlab.controllers.robust_kernels import period_rate_kernel, rollout_rate_kernel

        n, k = self._n, self._kernel
        q, v = x0[:n].copy(), x0[n:].copy()
        period_rate_kernel(k.chain, k.extra, self._rate, q, v, tau0.copy(), self._period)
        out = np.empty(2 * n)
        rollout_rate_kernel(k.chain, k.extra, self._rate, x0.copy(),
                            np.tile(tau0, (self._Nt, 1)), self._period, self._sub, out)

    def step(self, x_meas, desired, tau_hist, est, dhat, ring, ddot=None, t=None,
             reg_state=None):
        """One control step on plain arrays (the LeafSystem's update, testable alone).

        ``tau_hist`` (L n, oldest first), ``est`` (2n), ``dhat`` (n), ``ring`` (Nt n),
        ``ddot`` (n, the disturbance's rate, order 2) and ``reg_state`` (the gravity
        regressor's, at time ``t``) are updated in place; returns (u_k, P_k).
        """
        from armlab.controllers.robust_kernels import period_rate_kernel, rollout_rate_kernel

        n, T, k = self._n, self._period, self._kernel
        hist = tau_hist.reshape(-1, n)
        y = np.asarray(x_meas, float)
        ramp = self._order == 2 and ddot is not None
        if self._correction == "observer":
            q, v = est[:n].copy(), est[n:].copy()
            held = hist[0] + dhat + (0.5 * T) * ddot if ramp else hist[0] + dhat
            period_rate_kernel(k.chain, k.extra, self._rate, q, v, held, T)
            if ramp:
                dhat += T * ddot
            nu = y[:n] - q
            l = self._l
            q += l[0] * nu
            v += l[1] * nu
            Mq = self._dyn.mass_matrix(q)
            dhat += Mq @ (l[2] * nu)
            if ramp:
                ddot += Mq @ (l[3] * nu)
            est[:n], est[n:] = q, v
        else:
            est[:] = y
            if self._correction == "integral":
                rq = ring.reshape(self._Nt, n)
                err = y[:n] - rq[0]  # the prediction made one horizon ago for this instant
                dhat += (self._ki * T) * (self._dyn.mass_matrix(y[:n]) @ err)
        inputs = hist[1:] + dhat
        d_act = dhat
        if self._reg is not None and reg_state is not None:
            self._reg.update(reg_state, dhat, est[:n])
            slots, d_act = self._reg.offsets(reg_state, dhat, t - self._No * T,
                                             t + (self._Nt - self._No) * T)
            inputs = hist[1:] + slots
        elif ramp:  # the disturbance extrapolated over the horizon, mid-period values
            inputs = inputs + np.outer((np.arange(self._Nt) + 0.5) * T, ddot)
            d_act = dhat + (self._Nt + 0.5) * T * ddot
        p = np.empty(2 * n)
        rollout_rate_kernel(k.chain, k.extra, self._rate, est.copy(), inputs, T, self._sub, p)
        d = desired
        if np.isfinite(p).all() and np.isfinite(d_act).all():
            u = self._law(p[:n], p[n:], d[:n], d[n:2 * n], d[2 * n:]) - d_act
        else:  # a run that blew up: hand the watches a non-finite torque, not a crash
            u = np.full(n, np.nan)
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
        ddot = get(self._ddot).get_value().copy()
        regs = get(self._regs).get_value().copy() if self._reg is not None else None
        u, p = self.step(x, d, hist, est, dhat, ring, ddot, context.get_time(), regs)
        out = discrete_state.get_mutable_vector
        out(self._tau).SetFromVector(u)
        out(self._pred).SetFromVector(p)
        out(self._est).SetFromVector(est)
        out(self._dhat).SetFromVector(dhat)
        out(self._buf).SetFromVector(hist)
        out(self._ring).SetFromVector(ring)
        out(self._ddot).SetFromVector(ddot)
        if regs is not None:
            out(self._regs).SetFromVector(regs)


class HeldKappaLaw:
    """kappa (3.72) for a torque held over one period against a continuous damping.

    The local loop damps continuously (b qd(t), or c M(q) qd(t) when inertia-shaped)
    while the remote torque is held on [t_k + D, t_k + D + Ts). Compensating the
    damping at P_v, the velocity at the start of the hold, leaves b (qd_mean - P_v) ~
    b a_ref Ts / 2 uncancelled every period: c Ts / 2 = 10 % of the inertial torque at
    c = 20 1/s, a disturbance the low gains that the delay allows cannot reject. This
    law compensates the mean velocity of the hold interval when the arm accelerates
    at a_ref:

        tau = M a_ref + C v + (b + c M) (v + a_ref Ts / 2)  (+ G, as the model has it).

    Args:
        law: the KappaLaw on the model (its dyn's diagonal damping b, if any, is in it).
        period: Ts.
        damping_rate: c of the inertia-shaped damping the model also has.
    """

    def __init__(self, law, period: float, damping_rate: float = 0.0):
        self._law = law
        self.dyn = law.dyn
        self.gains = law.gains
        self._half = 0.5 * positive_float("period", period)
        self._b = law.dyn.damping if law.dyn.options.damping else None
        self._rate = float(damping_rate)

    def __call__(self, q, v, q_des, v_des, a_des) -> np.ndarray:
        tau = self._law(q, v, q_des, v_des, a_des)
        g = self.gains
        a_ref = a_des + g.kd * (v_des - v) + g.kp * (q_des - q)
        if self._b is not None:
            tau = tau + self._half * self._b * a_ref
        if self._rate > 0.0:
            # c M(q) qd averaged over the hold: M at the mid-interval configuration (the
            # M-dot qd share of d(M qd)/dt is as large as M a_ref along the path)
            tau = tau + self.dyn.mass_matrix(q + self._half * v) @ (
                self._rate * (v + self._half * a_ref))
        return tau
