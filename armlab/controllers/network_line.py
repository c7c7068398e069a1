"""A line whose delay follows a tabulated packet schedule: the playout buffer of the
delayed loop's network (:mod:`armlab.models.network`).

:class:`ScheduledLine` records its input every ``record_period`` (slot k is the value
the input held on [t_k, t_{k+1}); Drake hands it to the update at t_{k+1}) and, at
every tick of ``tick_period``, outputs the slot the table names for that tick:
``source[j] >= 0`` a recorded slot, ``-1`` the initial value (what the line held
before the run), ``-2`` the value it already outputs (a buffer underrun: hold), each
scaled by ``gain[j]`` (1, or a ramp down while the buffer stays dry). A packet's
plan along the path (``plan``, per slot: what the sender's feed-forward is for that
slot, :func:`armlab.controllers.network_schedule.path_plan`) serves slot s from an
earlier slot k as value_k + plan_s - plan_k: the feedback part of slot k held, its
feed-forward advanced along the path; without it slot s gets value_k itself (a held
copy). One periodic
update does both, recording first, so a slot due at the tick it is recorded is
delivered then. The output is a discrete state: it changes only at ticks.

Because the network is a function of seeds and indices only, the table is computed
before the run (:func:`command_schedule`, :func:`measurement_schedule`); the line
itself does no arithmetic on times.
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from armlab.errors import ArmlabInputError


class ScheduledLine(LeafSystem):
    """Input ``value`` (n), output ``delayed`` (n): the module docstring's line.

    Args:
        n: signal size.
        record_period: T, the period of the input's slots, s.
        tick_period: the output's tick, s (T / tick_period a whole number).
        source, gain: per tick j (j = 0 at t = 0): the slot to output (or -1, -2) and
            its scale; beyond the table the line holds.
        initial: the value before the run (n,).
        ring: slots kept (>= the largest age of a slot the table names, in slots, + 2).
        shift: 1 when the input is held between record instants (a controller's
            output: at t_{k+1} it still shows slot k), 0 when it is a sampled signal
            (the state: slot k is its value at t_k).
        plan: (slots, n) the sender's feed-forward per slot, or None: a slot served by
            an earlier one's packet gets that slot's value held.
        slot: per tick, the slot due then (-1 before the first; with ``plan``).
    """

    def __init__(self, n: int, record_period: float, tick_period: float, source, gain,
                 initial, ring: int, shift: int = 1, plan=None, slot=None):
        super().__init__()
        ratio = record_period / tick_period
        if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
            raise ArmlabInputError(f"the record period {record_period!r} s must be a whole "
                                   f"number of ticks of {tick_period!r} s")
        self._n, self._every, self._ring = int(n), int(round(ratio)), int(ring)
        self._shift = int(shift)
        self._source = np.asarray(source, dtype=np.int64)
        self._gain = np.asarray(gain, dtype=float)
        self._initial = np.asarray(initial, dtype=float).reshape(self._n)
        self._plan = self._slot = None
        if plan is not None:
            self._plan = np.asarray(plan, dtype=float).reshape(-1, self._n)
            self._slot = np.asarray(slot, dtype=np.int64)
            if self._slot.shape != self._source.shape:
                raise ArmlabInputError("a planned line needs the due slot of every tick "
                                       f"({self._source.size}), got {self._slot.size}")
        # state: [ring (ring x n), output (n), tick counter (1)]
        size = self._ring * self._n + self._n + 1
        self._x0 = np.concatenate([np.tile(self._initial, self._ring), self._initial, [0.0]])
        self._state = self.DeclareDiscreteState(size)
        self.DeclareVectorInputPort("value", self._n)
        self.DeclareVectorOutputPort(
            "delayed", BasicVector(self._n), self._output,
            prerequisites_of_calc={self.xd_ticket()})  # no feedthrough: no loop to break
        self.DeclarePeriodicDiscreteUpdateEvent(tick_period, 0.0, self._update)

    def _output(self, context, output):
        output.SetFromVector(self.output_of(context.get_discrete_state(self._state).get_value()))

    def output_of(self, x) -> np.ndarray:
        """What the line outputs in state ``x`` (its held output slot)."""
        R, n = self._ring, self._n
        return x[R * n:R * n + n]

    def initial_state(self) -> np.ndarray:
        """The state at rest: every slot and the output at the initial value."""
        return self._x0.copy()

    def records(self, x) -> bool:
        """Whether the tick the state ``x`` is at records the input (a slot boundary)."""
        j = int(round(x[-1]))
        return j % self._every == 0 and j // self._every - self._shift >= 0

    def advance(self, x, value) -> np.ndarray:
        """The state after the tick that ``x`` is at (a new array): ``value`` (the input
        then; read only where :meth:`records`) recorded first, then the output set from
        the table (module docstring)."""
        x = np.array(x, dtype=float)
        n, R = self._n, self._ring
        j = int(round(x[-1]))
        slot = j // self._every - self._shift
        if j % self._every == 0 and slot >= 0:
            x[(slot % R) * n:(slot % R + 1) * n] = value
        out = x[R * n:R * n + n]
        src = self._source[j] if j < self._source.size else -2
        g = self._gain[j] if j < self._gain.size else 1.0
        if src >= 0:
            out = x[(src % R) * n:(src % R + 1) * n] * g
            if self._plan is not None and self._slot[j] != src:
                out = out + (self._plan[self._slot[j]] - self._plan[src])
        elif src == -1:
            out = self._initial * g
        else:
            out = out * g
        x[R * n:R * n + n] = out
        x[-1] = j + 1
        return x

    def _update(self, context, discrete_state):
        x = context.get_discrete_state(self._state).get_value()
        value = self.get_input_port(0).Eval(context) if self.records(x) else None
        discrete_state.get_mutable_vector(self._state).SetFromVector(self.advance(x, value))
