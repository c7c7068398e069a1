"""An S-curve (2.9) of :mod:`armlab.optimization.trajectory` as a desired path
(:class:`~armlab.paths.DesiredPath`)."""

from __future__ import annotations

import numpy as np

from armlab.paths import DesiredSample
from armlab.validation import positive_float


class SCurvePath:
    """The S-curve (2.9) as a desired path (``sample``, ``q``, ``start``, ``duration``)."""

    def __init__(self, curve, duration: float):

        self._sample_type = DesiredSample
        self.curve = curve
        self.duration = positive_float("duration", duration)
        self.start = curve.initial
        self.end = np.asarray(curve.evaluate(np.array([self.duration]))["q"])[:, 0]

    def sample(self, t: float):
        t = min(max(float(t), 0.0), self.duration)
        s = self.curve.evaluate(np.array([t]))
        return self._sample_type(s["q"][:, 0], s["qd"][:, 0], s["qdd"][:, 0])

    def q(self, t: float) -> np.ndarray:
        return self.sample(t).q

    def sample_many(self, times):
        s = [self.sample(float(t)) for t in np.asarray(times, float)]
        return (np.array([x.q for x in s]), np.array([x.v for x in s]),
                np.array([x.a for x in s]))
