"""A packet network between the remote side and the robot, one direction at a time:
latency with jitter and drift, Bernoulli and bursty (Gilbert-Elliott) loss,
reordering; and what the two sides can learn from timestamps.

Everything here is a pure function of a seed and packet indices (numpy's PCG64 keyed
by ``(seed, stream, part)``, a generator per kind of draw), so a run's network is the
same on every machine, whatever the length of the table, and can be tabulated before
the run (:mod:`armlab.controllers.network_line` plays it).

One direction, packet k sent at t_k (sender's clock), arrives at

    a_k = t_k + d_0 + r t_k + j_k      (lost: a_k = inf),

with d_0 the base latency, r a slow drift (s/s), j_k >= 0 the jitter: ``"uniform"``
on [0, w], or ``"gamma"`` with mean w and shape k_g (a heavy right tail, as measured
on wide-area links); the minimum delay is d_0 (at t = 0). Without reordering
(``fifo``) a packet never overtakes the one before it (a_k = max(a_k, a_{k-1})).
Loss: each packet is lost with probability p (Bernoulli), and independently a
two-state Gilbert-Elliott chain (good -> bad with p_gb, bad -> good with p_bg per
packet) loses every packet sent in the bad state: bursts of mean length 1 / p_bg.

Clocks. The robot's clock reads t + theta (an offset unknown to the remote side).
NTP's exchange gives, for a command stamped t1 (remote clock), received at t2 and
answered at t3 (robot clock) and received back at t4 (remote clock), the offset
sample ((t2 - t1) + (t3 - t4)) / 2 and the round trip (t4 - t1) - (t3 - t2); the
offset sample is off by (d_up - d_down) / 2, smallest on the exchanges with the
smallest round trip, which :func:`offset_estimates` keeps (Mills' clock filter);
:func:`mean_round_trip_at` averages the round trips of exchanges old enough to have
completed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armlab.errors import ArmlabInputError
from armlab.validation import nonnegative_float, probability

JITTERS = ("none", "uniform", "gamma")


@dataclass(frozen=True)
class Link:
    """One direction of the network (module docstring).

    Attributes:
        latency: d_0, the base (and minimum) one-way delay, s.
        jitter: ``"none"``, ``"uniform"`` (on [0, jitter_s]) or ``"gamma"`` (mean
            jitter_s, shape ``gamma_shape``).
        jitter_s: the jitter's width or mean, s.
        gamma_shape: k_g of the gamma jitter (> 0; 1 is exponential).
        drift: r, the latency's slow drift, s per s (>= 0).
        loss: Bernoulli loss probability per packet, [0, 1).
        burst_enter, burst_leave: Gilbert-Elliott p_gb and p_bg per packet (0, 1: no
            bursts).
        reorder: whether a packet may overtake the one sent before it.
    """

    latency: float = 0.0
    jitter: str = "none"
    jitter_s: float = 0.0
    gamma_shape: float = 2.0
    drift: float = 0.0
    loss: float = 0.0
    burst_enter: float = 0.0
    burst_leave: float = 1.0
    reorder: bool = True

    def __post_init__(self):
        nonnegative_float("network latency", self.latency, "s")
        if self.jitter not in JITTERS:
            raise ArmlabInputError(f"unknown jitter {self.jitter!r}; choose from "
                                   f"{', '.join(JITTERS)}")
        nonnegative_float("--jitter-width", self.jitter_s, "s")
        if nonnegative_float("gamma shape", self.gamma_shape) == 0:
            raise ArmlabInputError("gamma shape must be > 0, got 0")
        nonnegative_float("latency drift", self.drift, "s/s")
        probability("--loss", self.loss)
        probability("burst entry probability", self.burst_enter)
        if probability("burst exit probability", self.burst_leave, upper_open=False) == 0:
            raise ArmlabInputError("burst exit probability must be > 0 (a burst must end), "
                                   "got 0")

    @property
    def max_jitter(self) -> float:
        """The jitter's bound (uniform) or its 99.9 % quantile (gamma), s."""
        if self.jitter == "uniform":
            return self.jitter_s
        if self.jitter == "gamma" and self.jitter_s > 0:
            from scipy.stats import gamma

            k = self.gamma_shape
            return float(gamma.ppf(0.999, k, scale=self.jitter_s / k))
        return 0.0

    @property
    def mean_delay(self) -> float:
        """E[d] at t = 0, s."""
        mean_j = self.jitter_s / 2 if self.jitter == "uniform" else (
            self.jitter_s if self.jitter == "gamma" else 0.0)
        return self.latency + mean_j


#: The draws of a direction, each from its own generator: packet k's jitter, its
#: Bernoulli loss and the burst chain's k-th step are then the k-th draws of their own
#: streams, the same however many packets are drawn (one generator for all three made
#: the losses depend on how many jitters came before them, i.e. on the table's length).
JITTER_DRAWS, LOSS_DRAWS, BURST_DRAWS = 0, 1, 2


def _rng(seed: int, stream: int, part: int) -> np.random.Generator:
    key = [int(seed), int(stream), int(part)]
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence(key)))


def _jitter(link: Link, rng, n: int) -> np.ndarray:
    if link.jitter == "uniform" and link.jitter_s > 0:
        return rng.random(n) * link.jitter_s
    if link.jitter == "gamma" and link.jitter_s > 0:
        k = link.gamma_shape
        return rng.gamma(k, link.jitter_s / k, n)
    return np.zeros(n)


def _lost(link: Link, seed: int, stream: int, n: int) -> np.ndarray:
    lost = _rng(seed, stream, LOSS_DRAWS).random(n) < link.loss
    if link.burst_enter > 0:
        u = _rng(seed, stream, BURST_DRAWS).random(n)
        bad = False
        burst = np.zeros(n, dtype=bool)
        for k in range(n):  # the chain's state when packet k is sent
            bad = (u[k] >= link.burst_leave) if bad else (u[k] < link.burst_enter)
            burst[k] = bad
        lost |= burst
    return lost


def arrivals(link: Link, send_times, seed: int, stream: int) -> np.ndarray:
    """Arrival times (sender's clock scale, s; inf when lost) of packets sent at
    ``send_times`` (increasing), drawn from ``(seed, stream)`` only."""
    t = np.asarray(send_times, dtype=float)
    jitter = _jitter(link, _rng(seed, stream, JITTER_DRAWS), t.size)
    a = t + link.latency + link.drift * np.maximum(t, 0.0) + jitter
    if not link.reorder:
        a = np.maximum.accumulate(a)
    a[_lost(link, seed, stream, t.size)] = np.inf
    return a


def offset_estimates(t1, t2, t3, t4) -> tuple[np.ndarray, np.ndarray]:
    """NTP's clock filter: for each exchange, in order of completion ``t4``, the offset
    sample of the exchange with the smallest round trip completed so far (the clock
    offset is constant here, so all history counts; its error is half the up/down
    asymmetry of that exchange, bounded by half its excess round trip, a bound that
    only shrinks), and the round trip; NaN before the first. Lost exchanges carry
    ``t4 = inf``."""
    t1, t2, t3, t4 = (np.asarray(x, dtype=float) for x in (t1, t2, t3, t4))
    with np.errstate(invalid="ignore"):  # lost exchanges: inf - inf
        theta = ((t2 - t1) + (t3 - t4)) / 2.0
        delta = (t4 - t1) - (t3 - t2)
    order = np.argsort(t4, kind="stable")
    ok = np.isfinite(t4[order])
    off = np.full(t4.size, np.nan)
    d_sorted = np.where(ok, delta[order], np.inf)
    best = np.minimum.accumulate(d_sorted)
    # the index of the running minimum, in completion order
    is_new = np.concatenate([[True], d_sorted[1:] < best[:-1]])
    pick = np.maximum.accumulate(np.where(is_new, np.arange(order.size), 0))
    off[order] = np.where(ok, theta[order][pick], np.nan)
    return off, np.where(np.isfinite(t4), delta, np.nan)


def mean_round_trip_at(times, t1, t4, delta, margin: float = 1.5) -> np.ndarray:
    """The mean round trip known at each of ``times``: over the exchanges sent at
    least ``margin`` x the longest round trip seen so far before (those have completed
    unless lost, so the mean is not biased towards the short ones that complete
    first); NaN before there are any."""
    t1, t4, delta = (np.asarray(x, dtype=float) for x in (t1, t4, delta))
    out = np.full(np.shape(times), np.nan)
    done = np.isfinite(t4)
    by_end = np.argsort(np.where(done, t4, np.inf), kind="stable")
    rmax = np.maximum.accumulate(np.where(done[by_end], delta[by_end], -np.inf))
    ends = np.where(done, t4, np.inf)[by_end]
    for i, t in enumerate(np.asarray(times, dtype=float)):
        m = np.searchsorted(ends, t, side="right")
        if m == 0:
            continue
        sel = done & (t4 <= t) & (t1 <= t - margin * rmax[m - 1])
        if sel.any():
            out[i] = float(delta[sel].mean())
    return out


def estimate_at(times, completed_at, values) -> np.ndarray:
    """The latest estimate completed by each of ``times`` (NaN before the first)."""
    completed_at = np.asarray(completed_at, dtype=float)
    values = np.asarray(values, dtype=float)
    ok = np.isfinite(completed_at) & np.isfinite(values)
    c, v = completed_at[ok], values[ok]
    order = np.argsort(c, kind="stable")
    c, v = c[order], v[order]
    idx = np.searchsorted(c, np.asarray(times, dtype=float), side="right") - 1
    out = np.full(np.shape(times), np.nan)
    has = idx >= 0
    out[has] = v[idx[has]]
    return out
