"""Predictor feedback that corrects itself from what the measurements reveal.

The seed's predictor (3.7)-(3.8) rolls the model out from the measured X(t_k) over the
torques in flight. Everything it does not know (a model error, a payload, friction,
noise on the differenced velocities) it integrates open loop over D. This scheme keeps
the roll-out but feeds it a *corrected* initial state and a *disturbance torque*
estimated from the measurements::

    measured at t_k: y_k = q(s_k) (+ noise, quantization), s_k = t_k - D_o
    observer:        (q^, v^, d^) at s_k, from y_k and the torque applied on [s_{k-1}, s_k)
    prediction:      P_k = roll-out of the model from (q^, v^) over D_o + D under the
                     torques in flight plus d^ (held constant over the horizon)
    law (kappa):     u_k = kappa(P_k, q_des(t_k + D)) - d^      (the controller's job)

The observer (``correction="observer"``) is an extended-state (disturbance) observer,
the standard way to reject unknown constant torques in motion control (Ohnishi's DOB;
Han's ESO; with a predictor: the "disturbance observer + predictor" of e.g. Sanz,
Garcia, Albertos, Automatica 2016, "Enhanced disturbance rejection for a
predictor-based control of LTI systems with input delay"). Per joint it is the
current-estimator form of a triple integrator in (q, qd, a_d):

    prior:  (q-, v-) = one period of the model (RK4) from (q^, v^) under u_applied + d^
    innov:  nu = y_k - q-
    update: q^ = q- + l1 nu,  v^ = v- + l2 nu,  d^ = d^ + M(q^) l3 nu,

with (l1, l2, l3) placing the three poles of the linearized error dynamics at
exp(-w_o Ts) (:func:`observer_gains`). It uses the angles only, never the
differenced velocities, so it also filters the measurement noise, and its
disturbance estimate absorbs whatever constant torque the model lacks.

``correction="integral"`` is the simpler alternative: the state is the
measured X(t_k) as in the seed, and d^ integrates the prediction error, the measured q
against the prediction made for that instant one horizon earlier
(d^ += k_i Ts M(q) (y_k - P_q made for s_k)). ``"none"`` is the plain roll-out from the
measured state.

:class:`ObserverPredictor` is a *scheme* with the interface of
:mod:`armlab.controllers.predictor` (``initial_state``, ``step``, ``describe``, a
flat state vector), so :class:`armlab.controllers.predictor_system.PredictorSystem`
runs it as its own block between the measurement and kappa; its extra outputs
(:attr:`ObserverPredictor.extra_outputs`) are the disturbance estimate kappa subtracts
and the corrected state.
"""

from __future__ import annotations

import math

import numpy as np

from armlab.errors import ArmlabInputError
from armlab.models.kernels.arm_model import KernelModel
from armlab.models.kernels.integrators import (
    METHOD_CODES,
    period_kernel,
    rollout_kernel,
)
from armlab.validation import positive_float, positive_int

CORRECTIONS = ("none", "observer", "integral")
_HEUN2, _RK4 = METHOD_CODES["heun2"], METHOD_CODES["rk4"]


def observer_gains(rate: float, period: float, disturbance_rate: float | None = None,
                   order: int = 1) -> np.ndarray:
    """Gains of the current-estimator observer of q'' = a_d with a disturbance model
    of ``order`` 1 (a_d constant: gains l1, l2, l3) or 2 (a_d ramps: l1 ... l4).

    The per-period map is the one the scheme implements: q and v advance under the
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


class ObserverPredictor:
    """The corrected roll-out (module docstring) as a predictor scheme.

    State layout (:attr:`layout`): [torque history ((N + 1) n, oldest first: the torque
    that acted over the last measurement interval, then the N in flight), corrected
    state (2n), d^ (n), d^'s rate (n, order 2), predicted q of the last N steps (N n,
    the integral correction's record), the disturbance kappa subtracts now (n)].

    Args:
        dyn: the remote model (ArmDynamics: the arm behind the local loop, or the bare
            arm).
        period: Ts, s.
        steps: N, the periods the roll-out spans (D^ + D_o^, >= 1).
        correction: one of :data:`CORRECTIONS`.
        observer_rate: w_o, 1/s; disturbance_rate: the disturbance poles (default
            w_o); disturbance_order: 1 (constant) or 2 (ramp, extrapolated over the
            horizon).
        integral_gain: k_i, 1/s^2 (``"integral"``).
        initial_disturbance: d^(0), N m: the part of the held torque the model cannot
            explain (the arm at rest under it), so the model explains the rest state.
        substeps: heun2 sub-steps per period of the roll-out.
        prior_substeps: RK4 steps of the observer's one-period prior (more where the
            local damping makes the arm stiff,
            :func:`armlab.controllers.local_loop.substeps_for`).
    """

    name = "observer-rollout"
    backend = "compiled"
    extra_outputs = (("disturbance_estimate", "n"), ("estimate", "2n"))

    def __init__(self, dyn, period: float, steps: int, correction: str = "observer",
                 observer_rate: float = 15.0, disturbance_rate: float | None = None,
                 disturbance_order: int = 1, integral_gain: float = 0.5,
                 initial_disturbance=None, substeps: int = 1, prior_substeps: int = 1):
        if correction not in CORRECTIONS:
            raise ArmlabInputError(f"unknown correction {correction!r}; choose from "
                                   f"{', '.join(CORRECTIONS)}")
        self.dyn = dyn
        self.n = n = dyn.n
        self.period = positive_float("period", period)
        self.steps = N = positive_int("predictor horizon (periods)", steps)
        self.substeps = positive_int("substeps", substeps)
        self.prior_substeps = positive_int("observer prior substeps", prior_substeps)
        self.correction = correction
        self.order = int(disturbance_order)
        self._l = observer_gains(observer_rate, self.period, disturbance_rate, self.order) \
            if correction == "observer" else np.zeros(4)
        self._ki = positive_float("integral gain", integral_gain) \
            if correction == "integral" else 0.0
        d0 = np.zeros(n) if initial_disturbance is None else \
            np.asarray(initial_disturbance, float)
        if d0.shape != (n,) or not np.all(np.isfinite(d0)):
            raise ArmlabInputError(f"initial disturbance must be {n} finite torques, got "
                                   f"{initial_disturbance!r}")
        self._d0 = d0
        self._kernel = KernelModel(dyn)
        b = (N + 1) * n
        self.layout = {"hist": slice(0, b), "est": slice(b, b + 2 * n),
                       "dhat": slice(b + 2 * n, b + 3 * n),
                       "ddot": slice(b + 3 * n, b + 4 * n),
                       "ring": slice(b + 4 * n, b + 4 * n + N * n),
                       "d_act": slice(b + 4 * n + N * n, b + 5 * n + N * n)}
        self.size = b + 5 * n + N * n
        self._describe = {
            "predictor": self.name, "correction": correction, "horizon_steps": N,
            "method": "heun2", "substeps": self.substeps,
            "prior_substeps": self.prior_substeps, "backend": self.backend,
            "observer_rate_1_s": float(observer_rate) if correction == "observer" else None,
            "disturbance_rate_1_s": (float(disturbance_rate or observer_rate)
                                     if correction == "observer" else None),
            "disturbance_order": self.order,
            "integral_gain": self._ki if correction == "integral" else None}

    def describe(self) -> dict:
        return dict(self._describe)

    def initial_state(self, x0, u_init) -> np.ndarray:
        """At rest at x0 with ``u_init`` sent before t = 0 (every slot of the history)
        and d^ = the initial disturbance."""
        L, n = self.layout, self.n
        s = np.zeros(self.size)
        s[L["hist"]] = np.tile(np.asarray(u_init, float), self.steps + 1)
        s[L["est"]] = np.asarray(x0, float)
        s[L["dhat"]] = self._d0
        s[L["ring"]] = np.tile(np.asarray(x0, float)[:n], self.steps)
        s[L["d_act"]] = self._d0
        return s

    def disturbance_estimate(self, s) -> np.ndarray:
        """The torque kappa subtracts (d^ over the horizon), N m."""
        return s[self.layout["d_act"]].copy()

    def estimate(self, s) -> np.ndarray:
        """The corrected state the roll-out starts from."""
        return s[self.layout["est"]].copy()

    def step(self, s, x, u_last) -> np.ndarray:
        """Push the torque sent last period, correct, roll out; ``s`` in place; P."""
        n, T, k, L = self.n, self.period, self._kernel, self.layout
        hist = s[L["hist"]].reshape(-1, n)
        hist[:-1] = hist[1:]
        hist[-1] = u_last
        est, dhat, ddot = s[L["est"]], s[L["dhat"]], s[L["ddot"]]
        y = np.asarray(x, float)
        ramp = self.order == 2
        if self.correction == "observer":
            q, v = est[:n].copy(), est[n:].copy()
            held = hist[0] + dhat + (0.5 * T) * ddot if ramp else hist[0] + dhat
            period_kernel(k.chain, k.extra, _RK4, q, v, np.ascontiguousarray(held), T,
                          self.prior_substeps)
            if ramp:
                dhat += T * ddot
            nu = y[:n] - q
            l = self._l
            q += l[0] * nu
            v += l[1] * nu
            Mq = self.dyn.mass_matrix(q)
            dhat += Mq @ (l[2] * nu)
            if ramp:
                ddot += Mq @ (l[3] * nu)
            est[:n], est[n:] = q, v
        else:
            est[:] = y
            if self.correction == "integral":
                rq = s[L["ring"]].reshape(self.steps, n)
                err = y[:n] - rq[0]  # the prediction made one horizon ago for this instant
                dhat += (self._ki * T) * (self.dyn.mass_matrix(y[:n]) @ err)
        inputs = hist[1:] + dhat
        d_act = dhat
        if ramp:  # the disturbance extrapolated over the horizon, mid-period values
            inputs = inputs + np.outer((np.arange(self.steps) + 0.5) * T, ddot)
            d_act = dhat + (self.steps + 0.5) * T * ddot
        p = np.empty(2 * n)
        rollout_kernel(k.chain, k.extra, _HEUN2, est.copy(), np.ascontiguousarray(inputs),
                       T, self.substeps, p)
        s[L["d_act"]] = d_act
        if self.correction == "integral":
            rq = s[L["ring"]].reshape(self.steps, n)
            rq[:-1] = rq[1:]
            rq[-1] = p[:n]
        return p
