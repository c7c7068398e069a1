"""The predictor of (3.7) as its own Drake block: measured X(t) -> P(t) = X(t + D).

In the loop of Chapter 3 it stands between the measurement and the control law::

    X --> [PredictorSystem] --P--> [kappa] --U--> [DiscreteTimeDelay] --> plant
               ^                            |
               +-------- sent torque -------+

Every period Ts, at t_k, the block reads the measured state X(t_k) and the torque the
controller is holding, U_{k-1} (sent at t_{k-1}; the controller updates at the same
instant, on the same pre-update context), and steps its scheme
(:mod:`armlab.controllers.predictor`: the roll-out or the integral recursion (3.8))
to P(t_k). P(t_k) is an *output computed from the inputs and the scheme's state*, not
a held state, so that the controller's update at t_k acts on P(t_k) itself: both
discrete updates of one instant see the same pre-update context, so a held P would
reach the law one period late. The step is a cache entry, evaluated once per period
(by the law's update or by a logger, whichever asks first); the block's own update at
t_k stores the stepped scheme state (the record of sent torques and, for (3.8), the
increments).

Adaptive. Built with ``scheme_of`` (base parameters -> a scheme of the same
kind and layout on that model), the block declares a ``theta_hat`` input and steps, at
each t_k, the scheme of the estimate it reads there (schemes are cached by estimate:
an identifier changes it only at its events).

Testable alone: fix ``measured_state`` and ``sent_torque``, advance, read
``predicted_state``.
"""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem, ValueProducer

from armlab.errors import ArmlabInputError
from armlab.validation import as_vector, positive_float


class PredictorSystem(LeafSystem):
    """P(t_k) of (3.8)/(3.11), sampled every ``period``.

    Ports:
        measured_state (input, 2n): X(t_k) = [q; qd] as measured.
        sent_torque (input, n): the torque the controller holds at t_k (U_{k-1}).
        predicted_state (output, 2n): P(t_k), a prediction of X(t_k + D^).
        and one output per entry of the scheme's ``extra_outputs`` (e.g.
        ``disturbance_estimate``, ``estimate`` of
        :class:`armlab.controllers.observer_predictor.ObserverPredictor`).

    Args:
        scheme: a predictor of :mod:`armlab.controllers.predictor` (``step``,
            ``initial_state``, ``n``, ``describe``).
        period: Ts, s (the scheme's period).
        initial_state: X(0), which with ``initial_torque`` fills the history (3.9).
        initial_torque: what was sent before t = 0 (the delay line's contents).
        scheme_of: ``beta -> scheme`` on the model of base parameters ``beta`` (same
            kind and state layout as ``scheme``); declares the ``theta_hat`` input.
        parameters: the number of base parameters (the input's width).
    """

    def __init__(self, scheme, period: float, initial_state, initial_torque,
                 scheme_of=None, parameters: int = 0):
        super().__init__()
        n = scheme.n
        self._scheme = scheme
        self._scheme_of, self._schemes = scheme_of, {}
        self._period = positive_float("period", period)
        if abs(self._period - scheme.period) > 1e-12:
            raise ArmlabInputError(f"the predictor's period {scheme.period!r} s differs from "
                                   f"the block's {period!r} s")
        x0 = as_vector("initial state", initial_state, 2 * n)
        u0 = as_vector("initial torque", initial_torque, n)
        self._s = self.DeclareDiscreteState(BasicVector(scheme.initial_state(x0, u0)))
        self._x_in = self.DeclareVectorInputPort("measured_state", 2 * n)
        self._u_in = self.DeclareVectorInputPort("sent_torque", n)
        self._theta_in = (self.DeclareVectorInputPort("theta_hat", int(parameters))
                          if scheme_of is not None else None)
        # (stepped scheme state, P): one step per period, shared by output and update
        self._step = self.DeclareCacheEntry(
            "predictor step",
            ValueProducer(allocate=lambda: AbstractValue.Make((np.zeros(0), np.zeros(0))),
                          calc=self._calc_step),
            {self.xd_ticket(), self.all_input_ports_ticket()})
        self.DeclareVectorOutputPort("predicted_state", BasicVector(2 * n), self._calc_output,
                                     prerequisites_of_calc={self._step.ticket()})
        # a scheme may offer more of its stepped state (the observer's disturbance
        # estimate, its corrected state): one port each, from the same step
        for name, size in getattr(scheme, "extra_outputs", ()):
            width = {"n": n, "2n": 2 * n}[size]
            self.DeclareVectorOutputPort(
                name, BasicVector(width),
                lambda context, output, name=name: output.SetFromVector(
                    getattr(self._scheme_at(context), name)(self._step.Eval(context)[0])),
                prerequisites_of_calc={self._step.ticket()})
        self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._update)
        self._n = n

    @property
    def scheme(self):
        """The numerical predictor this block steps."""
        return self._scheme

    @property
    def period(self) -> float:
        return self._period

    def describe(self) -> dict:
        return self._scheme.describe()

    def _scheme_at(self, context):
        """The scheme of the estimate on ``theta_hat`` (the fixed one without it)."""
        if self._theta_in is None:
            return self._scheme
        theta = self._theta_in.Eval(context)
        key = theta.tobytes()
        if key not in self._schemes:
            self._schemes[key] = self._scheme_of(theta.copy())
        return self._schemes[key]

    def _calc_step(self, context, value) -> None:
        s = context.get_discrete_state(self._s).get_value().copy()
        x = self._x_in.Eval(context)
        u = self._u_in.Eval(context)
        p = self._scheme_at(context).step(s, x, u)
        value.set_value((s, np.asarray(p, dtype=float)))

    def _calc_output(self, context, output) -> None:
        output.SetFromVector(self._step.Eval(context)[1])

    def _update(self, context, discrete_state) -> None:
        discrete_state.get_mutable_vector(self._s).SetFromVector(
            self._step.Eval(context)[0])
