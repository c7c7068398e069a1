"""Desired joint trajectories for the two-link experiments of Sec. 4.3-4.4.

A :class:`JointReference` outputs ``desired = [q_des, qd_des, qdd_des]`` (2 + 2 + 2)
from a function of time: :func:`constant` for regulation (Sec. 4.3) or
:func:`seed_tracking` for the trajectory (4.51)-(4.56) (Sec. 4.4).
"""

from __future__ import annotations

import math
from typing import Callable

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from armlab.validation import as_vector


def constant(q_des) -> Callable[[float], tuple]:
    """Regulation to ``q_des`` (rates and accelerations zero)."""
    q1, q2 = as_vector("q_des", q_des, 2)
    return lambda t: (q1, q2, 0.0, 0.0, 0.0, 0.0)


def seed_tracking(t: float) -> tuple:
    """(4.51)-(4.56): ``(q1, q2, qd1, qd2, qdd1, qdd2)`` at time ``t >= 0``."""
    t = max(float(t), 0.0)
    pi = math.pi
    q1 = -pi / 8.0 * math.atan(0.004 * t**3.5) + pi / 2.5
    d7 = t**7 + 62500.0
    qd1 = -875.0 * pi * t**2.5 / (8.0 * d7)
    qdd1 = 875.0 * pi * t**1.5 * (9.0 * t**7 - 312500.0) / (16.0 * d7**2)
    w = pi / 20.0
    q2 = -pi / 36.0 * math.cos(w * t) - pi / 18.0
    qd2 = pi**2 / 720.0 * math.sin(w * t)
    qdd2 = pi**3 / 14400.0 * math.cos(w * t)
    return q1, q2, qd1, qd2, qdd1, qdd2


class JointReference(LeafSystem):
    """Output port ``desired``: ``[q_des(2), qd_des(2), qdd_des(2)]`` at the context time."""

    def __init__(self, trajectory: Callable[[float], tuple]):
        super().__init__()
        self._trajectory = trajectory
        self.DeclareVectorOutputPort("desired", 6, self._calc,
                                     prerequisites_of_calc={self.time_ticket()})

    def _calc(self, context, output: BasicVector) -> None:
        output.SetFromVector(np.array(self._trajectory(context.get_time()), dtype=float))

    def evaluate(self, t: float) -> np.ndarray:
        """The desired vector at ``t`` (post-processing)."""
        return np.array(self._trajectory(t), dtype=float)
