"""The executed motion as a cost (:class:`~armlab.diagrams.executed_motion.ExecutedMotion`):
:class:`ExecutedEnergyBlock`, the Drake cost block that replaces the StaticMap of
Fig. 2.7 (one executed motion per ES iteration, its noise keyed by the iteration), and
:func:`energy_batch_parallel`, a batch of motions over forked worker processes (the
GA's population; the same numbers for any number of workers).
"""

from __future__ import annotations

import multiprocessing as mp

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from armlab.diagrams.executed_motion import STREAM_ES, ExecutedMotion, ExecutedResult
from armlab.optimization.trajectory import B_SCALE

_POOL_MOTION = None


def _pool_energy(job):
    rows, first = job
    return _POOL_MOTION.energy_batch(rows, first=first)


def energy_batch_parallel(motion: ExecutedMotion, B, workers: int = 1,
                          first: int | None = None) -> np.ndarray:
    """:meth:`ExecutedMotion.energy_batch` over ``workers`` forked processes (the same
    numbers: each row's noise is keyed by its position ``first + i``, not by the
    worker that runs it)."""
    global _POOL_MOTION
    B = np.atleast_2d(np.asarray(B, dtype=float))
    if workers <= 1 or B.shape[0] < 2:
        return motion.energy_batch(B, first=first)
    _POOL_MOTION = motion
    parts = np.array_split(np.arange(B.shape[0]), workers)
    jobs = [(B[p], None if first is None else first + int(p[0])) for p in parts if p.size]
    with mp.get_context("fork").Pool(workers) as pool:
        out = pool.map(_pool_energy, jobs)
    motion.evaluations += B.shape[0]
    return np.concatenate(out)


class ExecutedEnergyBlock(LeafSystem):
    """The cost block of Fig. 2.7 on the robot: one executed motion per ES iteration.

    Ports:
        B (input, 7): the probe, in the ES's units (B_n = B x 10^4 by default).
        iteration (input, 1): the seeker's iteration l (its ``iteration`` port, which
            :func:`armlab.diagrams.extremum_seeking.make_es_diagram` connects): the
            motion of iteration l measures the noise of ``(STREAM_ES, l)``. Left
            unconnected, the block numbers the distinct probes itself.
        cost (output, 1): the energy the plant measured, J.
        tracking_error (output, 1): max |q_des - q| of that motion, rad.
        saturated (output, 1): 1 if a command reached an effort limit, else 0.

    The outputs of one iteration come from one motion (cached per iteration).

    Args:
        motion: :class:`ExecutedMotion`.
        scale: B = input / scale (default :data:`B_SCALE`, the normalization (2.25)).
    """

    def __init__(self, motion: ExecutedMotion, scale: float = B_SCALE):
        super().__init__()
        self.motion = motion
        self._scale = float(scale)
        self.evaluations = 0
        self.history: list[dict] = []
        self._last = None
        self.DeclareVectorInputPort("B", motion.n)
        self._iteration = self.DeclareVectorInputPort("iteration", 1)
        for name, calc in (("cost", self._calc_cost), ("tracking_error", self._calc_err),
                           ("saturated", self._calc_sat)):
            self.DeclareVectorOutputPort(name, BasicVector(1), calc,
                                         prerequisites_of_calc={self.all_input_ports_ticket()})

    def _which(self, context, Bn):
        """The evaluation at the input: the seeker's iteration, or (port unconnected)
        the count of distinct probes."""
        if self._iteration.HasValue(context):
            l = int(round(float(self._iteration.Eval(context)[0])))
            return l, self._last is None or self._last[0] != l
        fresh = self._last is None or not np.array_equal(self._last[2], Bn)
        return (self.evaluations if fresh else self._last[0]), fresh

    def result(self, context) -> ExecutedResult:
        """The motion of the probe at the input (run once per iteration)."""
        Bn = np.array(self.get_input_port(0).Eval(context), dtype=float)
        l, fresh = self._which(context, Bn)
        if fresh:
            r = self.motion.run(Bn / self._scale, key=(STREAM_ES, l))
            self.evaluations += 1
            self.history.append({"B": (Bn / self._scale).tolist(), "energy_J": r.energy_J,
                                 "tracking_max_abs_error_rad": r.tracking_max_abs_error_rad,
                                 "saturated": r.saturated})
            self._last = (l, r, Bn)
        return self._last[1]

    def _calc_cost(self, context, output):
        output.SetFromVector([self.result(context).energy_J])

    def _calc_err(self, context, output):
        output.SetFromVector([self.result(context).tracking_max_abs_error_rad])

    def _calc_sat(self, context, output):
        output.SetFromVector([float(self.result(context).saturated)])
