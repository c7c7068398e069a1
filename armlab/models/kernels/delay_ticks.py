"""The robot side of the delayed loop (3.7) over one control period at the robot's own
ticks: what arrives through a packet network and what the robot's encoders read
change at its firmware's ticks T_r, not only at the period's boundaries.

Over the period [t_k, t_k + Ts), Ts = m T_r, tick i begins at t_k + i T_r with

1. the playout buffers' outputs of that tick, the torque u_i and the predicted state
   ref_i (:class:`armlab.controllers.network_line.ScheduledLine`, played in Python
   before the period: they depend on the remote's packets only);
2. where the encoders read at that tick, q_i = Delta round((q(t_k + i T_r) + n_i) /
   Delta) and the filtered difference v_i
   (:func:`armlab.models.kernels.encoder.encoder_reading_into`,
   :func:`~armlab.models.kernels.encoder.encoder_filter_into`), held in ``side[15]``,
   which the local loop and observer read
   (:func:`armlab.models.kernels.delay_plant.robot_reads`) instead of the plant's state;
3. the robot side and plant over the tick under these held values, by the period's
   scheme (:func:`~armlab.models.kernels.delay_plant.advance_period`'s), its time
   into the period carried for the local stiffness's q_ref + qd_ref s.

These are the diagram's events: every discrete update of an instant reads the state
before any of them (the plant's q at the tick), and the continuous state integrates
between ticks under their new outputs.
"""

from __future__ import annotations

from armlab.models.kernels.delay_plant import (
    EXTRAPOLATED_EULER,
    RK4,
    actuator_into,
    extrapolated_period,
    implicit_period,
    rk4_period,
    robot_reads,
)
from armlab.models.kernels.encoder import encoder_filter_into, encoder_reading_into
from armlab.models.numba_cache import njit


@njit(cache=True)
def _tick(scheme, pchain, pextra, side, q, v, xi, u, ref, h, substeps, tol, ws, st, s0):
    """One tick of h from s0 into the period under held u, ref; False on a failed step."""
    if scheme == RK4:
        rk4_period(pchain, pextra, side, q, v, xi, u, ref, h, substeps, ws, st, s0)
        return True
    if scheme == EXTRAPOLATED_EULER:
        return extrapolated_period(pchain, pextra, side, q, v, xi, u, ref, h, substeps, tol,
                                   ws, st, s0)
    return implicit_period(pchain, pextra, side, q, v, xi, u, ref, h, substeps, ws, s0)


@njit(cache=True)
def advance_ticks(scheme, pchain, pextra, side, q, v, xi, u, ref, reads, noise,
                  resolution, lam, enc_tick, h, substeps, tol, ws, st, applied):
    """One period of the robot side as ``u.shape[0]`` ticks of h (module docstring):
    ``u`` (m, n), ``ref`` (m, 2n) per tick; ``reads`` (m,) whether the encoders read at
    the tick's start, with ``noise`` (m, n) the reading noise n_i, ``resolution``
    Delta, ``lam`` the filter's pole, ``enc_tick`` their T_r; ``substeps`` per tick.
    Then ``applied`` <- tau_act at the period's end (the last tick's held values: the
    loggers read before the updates of t_{k+1}). Returns False on a failed step."""
    m = u.shape[0]
    held = side[15]
    reading = ws[3][11]
    for i in range(m):
        if reads[i]:
            encoder_reading_into(q, noise[i], resolution, reading)
            encoder_filter_into(held[0], held[1], reading, lam, enc_tick)
        if not _tick(scheme, pchain, pextra, side, q, v, xi, u[i], ref[i], h, substeps, tol,
                     ws, st, i * h):
            return False
    rq, rv = robot_reads(side, q, v)
    actuator_into(side, rq, rv, xi, u[m - 1], ref[m - 1], 0.0, applied, ws)
    return True
