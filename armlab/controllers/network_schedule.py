"""The delayed loop's network, tabulated before the run: NTP clock synchronization,
the robot's playout of timestamped command packets, the remote side's playout of
measurement packets (:mod:`armlab.models.network` draws the packets;
:class:`~armlab.controllers.network_line.ScheduledLine` plays the tables).

Commands (remote -> robot). Slot k is kappa's command computed at t_k = k T. Its
packet is stamped with the robot-clock time at which it is to act,
alpha_k = t_k + theta_hat(t_k) + D_p (D_p the playout delay, theta_hat the remote's
estimate of the robot clock's offset), and carries the plan of the next ``plan``
slots, so that a packet lost or late is covered by an earlier one's plan
(packet-based predictive control). A plan along the path (:func:`path_plan`) is
kappa's command with its feed-forward advanced to each later slot: for slot s the
packet of slot k carries u_k + f_s - f_k, f_j kappa on its own model along the
desired path at the instant slot j aims at (zero tracking error), the feedback part
of u_k held; a held plan carries u_k itself. The robot acts on slot k at its stamped time if a packet covering it arrived
by then; a packet that arrives after its time is dropped (late = lost). With the
offset known the input delay is exactly D_p: constant and known to the predictor,
whatever the jitter below D_p. When nothing covers a slot the buffer has run dry:
the robot ``hold``s its last command, or (``ramp``) lets it decay with time constant
``ramp_s`` (safe only where the robot holds itself: local gravity compensation).

Clock synchronization runs from t = -sync (before the motion) on every packet: the
remote stamps t1, the robot its receipt t2 and the send t3 of the next measurement
packet, which echoes them; the remote reads t4 on its arrival
(:func:`armlab.models.network.offset_estimates`).

Measurements (robot -> remote). Sample j is the state at t_j, stamped by the robot
clock; the remote reads, at t_k, the newest sample that has arrived whose (estimated)
time is at most t_k - D_o (D_o the output playout delay), so that the predictor's
horizon D_o + D^ holds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from armlab.errors import ArmlabInputError
from armlab.io import finite_or_none
from armlab.models.network import (
    Link,
    arrivals,
    estimate_at,
    mean_round_trip_at,
    offset_estimates,
)

#: RNG streams of the two directions (the seed is the network part's).
UP, DOWN = 1, 2


@dataclass(frozen=True)
class Schedule:
    """A :class:`~armlab.controllers.network_line.ScheduledLine`'s table and figures."""

    source: np.ndarray
    gain: np.ndarray
    ring: int
    stats: dict = field(default_factory=dict)
    slot: np.ndarray | None = None  # per tick, the slot due then (-1 before the first)


def path_plan(f, slots: int, period: float, ahead: float) -> np.ndarray:
    """(slots, size): ``f(t)`` at t_k + ``ahead`` for every slot k (t_k = k period): the
    sender's feed-forward per slot, what a plan along the path advances (module
    docstring). ``f`` is a function of time alone, so the table is drawn before the
    run like the network's."""
    return np.array([f(k * period + ahead) for k in range(slots)], dtype=float)


@dataclass(frozen=True)
class ClockSync:
    """Offset and round-trip estimates at each command send time t_k (k >= 0)."""

    offset: np.ndarray
    round_trip: np.ndarray
    true_offset: float
    true_round_trip: float


def _ticks(times, tick: float) -> np.ndarray:
    return np.ceil(np.asarray(times) / tick - 1e-9).astype(np.int64)


def clock_sync(up: Link, down: Link, period: float, theta: float, sync: float,
               horizon: float, seed: int) -> ClockSync:
    """NTP's exchange on every command packet from t = -sync (module docstring)."""
    n_sync = int(round(sync / period))
    n = n_sync + int(math.ceil(horizon / period)) + 1
    send = (np.arange(n) - n_sync) * period
    a_up = arrivals(up, send, seed, UP)
    a_down = arrivals(down, send, seed, DOWN)  # measurement packets, same instants
    # the echo rides on the first measurement packet sent at or after the receipt
    j = np.minimum(np.ceil((a_up - send[0]) / period - 1e-9), n - 1)
    ok = np.isfinite(a_up)
    j = np.where(ok, j, 0).astype(np.int64)
    t3 = send[j] + theta
    t4 = np.where(ok, a_down[j], np.inf)
    off, delta = offset_estimates(send, a_up + theta, t3, t4)
    at = send[n_sync:]
    est = estimate_at(at, t4, off)
    rt = mean_round_trip_at(at, send, t4, delta)
    return ClockSync(np.where(np.isfinite(est), est, 0.0), rt, theta,
                     up.mean_delay + down.mean_delay)


def command_schedule(up: Link, period: float, tick: float, playout: float,
                     sync: ClockSync, plan: int, underrun: str, ramp_s: float,
                     horizon: float, seed: int, sync_s: float) -> Schedule:
    """The robot's playout of command packets (module docstring), per robot tick."""
    K = sync.offset.size
    t = np.arange(K) * period
    n_sync = int(round(sync_s / period))
    send = (np.arange(n_sync + K) - n_sync) * period
    every = arrivals(up, send, seed, UP)
    arrive = every[n_sync:]
    due_true = t + sync.offset + playout - sync.true_offset  # alpha_k - theta
    due = np.maximum.accumulate(np.maximum(_ticks(due_true, tick), 0))
    src = np.full(K, -2, dtype=np.int64)
    late = lost = 0
    for s in range(K):
        # the packets sent before the motion carry the remote's command then (the
        # line's initial value) and cover the first slots like any other's plan
        for k in range(s, max(s - plan, -n_sync - 1), -1):
            if every[n_sync + k] <= due_true[s] + 1e-12:
                src[s] = k if k >= 0 else -1
                break
        if src[s] != s:
            lost += int(not np.isfinite(arrive[s]))
            late += int(np.isfinite(arrive[s]))
    J = int(math.ceil(horizon / tick)) + 1
    source = np.full(J, -1, dtype=np.int64)
    slot = np.searchsorted(due, np.arange(J), side="right") - 1
    has = slot >= 0
    source[has] = src[slot[has]]
    gain = np.ones(J)
    dry = source == -2
    if underrun == "ramp":
        gain[dry] = math.exp(-tick / ramp_s)
    age = (np.arange(J) * tick - np.where(source >= 0, source, 0) * period) / period
    ring = int(np.ceil(age[source >= 0].max())) + 3 if np.any(source >= 0) else 3
    stats = {"late_packets": late, "lost_packets": lost, "slots": K,
             "underrun_s": float(dry[has].sum() * tick),
             "underrun_slots": int((src == -2).sum()),
             "offset_error_s": float(np.max(np.abs(sync.offset - sync.true_offset))),
             "offset_error_at_start_s": float(abs(sync.offset[0] - sync.true_offset)),
             "round_trip_estimate_at_start_s": finite_or_none(sync.round_trip[0]),
             "round_trip_estimate_after_1s_s": finite_or_none(
                 sync.round_trip[min(int(round(1.0 / period)), K - 1)]),
             "round_trip_true_mean_s": sync.true_round_trip}
    return Schedule(source, gain, ring, stats, np.where(has, slot, -1))


def measurement_schedule(down: Link, period: float, output_delay: float,
                         sync: ClockSync, horizon: float, seed: int,
                         sync_s: float) -> Schedule:
    """The remote's playout of measurement packets, per control period: the table
    entry of tick i is what kappa reads at t_{i+1} (the line's output before its own
    update there), the newest sample arrived by then whose estimated time is at most
    t_{i+1} - D_o (within half a period: the remote places each stamp on its own grid)."""
    K = sync.offset.size
    n_sync = int(round(sync_s / period))
    send = (np.arange(n_sync + K) - n_sync) * period
    arrive = arrivals(down, send, seed, DOWN)[n_sync:]
    t = np.arange(K) * period
    read = t + period
    believed = t + sync.true_offset  # the robot's stamp, read back with offset_hat
    source = np.full(K, -2, dtype=np.int64)
    stale = 0
    best = -1
    N_o = int(round(output_delay / period))
    for i in range(K):
        # a stamp within half a period of the playout instant is that instant's sample
        # (the offset estimate's error is far below a period)
        lim = read[i] - output_delay + period / 2
        cand = [j for j in range(max(best, 0), i + 1)
                if believed[j] - sync.offset[i] <= lim and arrive[j] <= read[i] + 1e-12]
        if cand:
            best = max(best, max(cand))
        if best >= 0:
            source[i] = best
            stale += int(best != i + 1 - N_o)
        else:
            source[i] = -1
    return Schedule(source, np.ones(K), N_o + 3 + stale_span(source, K),
                    {"stale_reads": stale})


def stale_span(source, K: int) -> int:
    """The largest age (in samples) of what the remote reads beyond its playout."""
    i = np.arange(K)
    ok = source >= 0
    return int(np.max(i[ok] - source[ok])) if ok.any() else 0


def check_playout(up: Link, playout: float, period: float) -> None:
    """The playout delay must cover the link's minimum delay (else every packet is
    late) and be at least one period."""
    if playout < period - 1e-12:
        raise ArmlabInputError(f"--delay (the playout delay) {playout!r} s must be at "
                               f"least one control period ({period!r} s)")
    if playout < up.latency:
        raise ArmlabInputError(f"--delay (the playout delay) {playout!r} s is shorter than "
                               f"the network's minimum delay {up.latency!r} s: every "
                               "packet would be late")
