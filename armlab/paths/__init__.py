"""Desired joint paths: what every loop in armlab tracks, behind one declared
interface (:class:`DesiredPath`).

* :mod:`armlab.paths.pick_place`: the seed's pick-and-place path on Baxter's right
  arm, the joint-space path of any other arm, and a path held at its start;
* :mod:`armlab.paths.scurve`: an S-curve (2.9) as a path;
* :mod:`armlab.paths.step`: a step at rest (a step response).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np


@dataclass(frozen=True)
class DesiredSample:
    """q_des, its velocity and acceleration at one time."""

    q: np.ndarray
    v: np.ndarray
    a: np.ndarray


@runtime_checkable
class DesiredPath(Protocol):
    """What a loop needs of a desired path: its start pose, its length, and the
    desired (q, qd, qdd) at a time or at many (rad, rad/s, rad/s^2; a path holds its
    end after ``duration``)."""

    start: np.ndarray
    duration: float

    def q(self, t: float) -> np.ndarray: ...

    def sample(self, t: float) -> DesiredSample: ...

    def sample_many(self, times) -> tuple[np.ndarray, np.ndarray, np.ndarray]: ...


__all__ = ["DesiredPath", "DesiredSample"]
