"""The robot's encoder and velocity filter at one firmware tick, compiled: the one
source of :class:`armlab.controllers.robot_encoder.RobotEncoder` (the diagram's block)
and of the compiled delayed loop's robot side
(:func:`armlab.models.kernels.delay_ticks.advance_ticks`).

At tick k (:mod:`armlab.controllers.robot_encoder`):

    q_k = Delta round((q(t_k) + n_k) / Delta),
    v_k = lam v_{k-1} + (1 - lam) (q_k - q_{k-1}) / T_r.

``round`` is numpy's (half to even), as the block's numpy code rounded.
"""

from __future__ import annotations

import numpy as np

from armlab.models.numba_cache import njit


@njit(cache=True)
def encoder_reading_into(q, noise, resolution, out):
    """out <- q_k = Delta round((q + n_k) / Delta) (Delta = 0: q + n_k, not quantized)."""
    for i in range(q.shape[0]):
        x = q[i] + noise[i]
        out[i] = resolution * np.rint(x / resolution) if resolution > 0 else x


@njit(cache=True)
def encoder_filter_into(q_held, v_held, reading, lam, tick):
    """(q_held, v_held) <- (q_k, v_k): the difference of the new reading against the
    held one, low-passed (module docstring); in place."""
    for i in range(reading.shape[0]):
        v_raw = (reading[i] - q_held[i]) / tick
        v_held[i] = lam * v_held[i] + (1.0 - lam) * v_raw
        q_held[i] = reading[i]
