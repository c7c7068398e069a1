"""A step at rest as a desired path (:class:`~armlab.paths.DesiredPath`): the loop's
step response, for the linear checks of the robust design."""

from __future__ import annotations

import numpy as np

from armlab.paths import DesiredSample


class StepPath:
    """q_des = q* for all t, starting from q* + step (a step response at rest)."""

    def __init__(self, q, step: float, duration: float):
        self._q = np.asarray(q, float)
        self.start = self._q + step
        self.end = self._q
        self.duration = float(duration)

    def q(self, t):
        return self._q.copy()

    def sample(self, t):
        z = np.zeros(self._q.size)
        return DesiredSample(self._q.copy(), z, z.copy())

    def sample_many(self, times):
        k, n = len(times), self._q.size
        return np.tile(self._q, (k, 1)), np.zeros((k, n)), np.zeros((k, n))
