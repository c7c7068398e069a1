"""The packet network: draws from seeds and indices only, loss processes at their
rates, NTP's offset error within its bound."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from armlab.errors import ArmlabInputError
from armlab.models.network import Link, arrivals, estimate_at, offset_estimates


def test_same_seed_same_packets_other_stream_other_packets():
    link = Link(0.1, "gamma", 0.05, loss=0.1, burst_enter=0.02, burst_leave=0.3)
    t = np.arange(2000) * 0.01
    a, b = arrivals(link, t, 7, 1), arrivals(link, t, 7, 1)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(np.isinf(a), np.isinf(arrivals(link, t, 7, 2)))


@pytest.mark.parametrize("p", [0.02, 0.05, 0.2])
def test_bernoulli_loss_happens_at_its_rate(p):
    n = 40_000
    lost = np.isinf(arrivals(Link(0.05, loss=p), np.arange(n) * 0.01, 3, 1)).mean()
    assert abs(lost - p) <= 4 * np.sqrt(p * (1 - p) / n)


@pytest.mark.parametrize("enter, leave", [(0.01, 0.5), (0.02, 0.2)])
def test_bursts_have_the_gilbert_elliott_length_and_share(enter, leave):
    n = 100_000
    lost = np.isinf(arrivals(Link(0.05, burst_enter=enter, burst_leave=leave),
                             np.arange(n) * 0.01, 5, 1))
    edges = np.flatnonzero(np.diff(np.concatenate([[0], lost.astype(int), [0]])))
    lengths = edges[1::2] - edges[::2]
    np.testing.assert_allclose(lengths.mean(), 1 / leave, rtol=0.1)
    np.testing.assert_allclose(lost.mean(), enter / (enter + leave), rtol=0.1)


def test_without_reordering_no_packet_overtakes():
    a = arrivals(Link(0.05, "uniform", 0.2, reorder=False), np.arange(5000) * 0.01, 1, 1)
    assert np.all(np.diff(a) >= 0)
    b = arrivals(Link(0.05, "uniform", 0.2), np.arange(5000) * 0.01, 1, 1)
    assert np.any(np.diff(b) < 0)


@settings(max_examples=40, deadline=None)
@given(theta=st.floats(-100, 100), up=st.floats(0, 0.5), down=st.floats(0, 0.5),
       w=st.floats(0, 0.3), seed=st.integers(0, 2**31))
def test_ntp_offset_error_is_within_half_the_best_exchanges_excess_delay(theta, up, down, w,
                                                                       seed):
    """|theta_hat - theta - (d_up0 - d_down0) / 2| <= (delta_best - d_up0 - d_down0) / 2:
    NTP cannot see a constant asymmetry, and beyond it errs by at most half the jitter
    of the exchange it trusts, whatever the offset."""
    T, n = 0.01, 300
    t1 = np.arange(n) * T
    a = arrivals(Link(up, "uniform", w), t1, seed, 1)
    b = arrivals(Link(down, "uniform", w), t1, seed, 2)
    t2 = a + theta
    t3 = t2 + 0.001  # answered a millisecond later
    t4 = b + 0.001 + (a - t1)  # the reply leaves at receipt + 1 ms, one down-delay later
    off, delta = offset_estimates(t1, t2, t3, t4)
    best = np.nanmin(delta)
    est = estimate_at([np.nanmax(t4)], t4, off)[0]
    err = abs(est - theta - (up - down) / 2)
    assert err <= (best - up - down) / 2 + 1e-9
    assert err <= w / 2 + 1e-9


@pytest.mark.parametrize("kwargs, needle", [
    (dict(jitter="uniform", jitter_s=-0.1), "-0.1"),
    (dict(loss=1.0), "--loss"),
    (dict(loss=-0.01), "-0.01"),
    (dict(burst_leave=0.0), "burst exit"),
    (dict(jitter="pareto"), "'pareto'"),
    (dict(latency=float("nan")), "nan"),
])
def test_bad_links_are_one_line_naming_the_value(kwargs, needle):
    with pytest.raises(ArmlabInputError, match=None) as info:
        Link(**kwargs)
    assert needle in str(info.value)


@pytest.mark.parametrize("link", [
    Link(latency=0.1, jitter="uniform", jitter_s=0.2, loss=0.05, burst_enter=0.01,
         burst_leave=0.5),
    Link(latency=0.05, jitter="gamma", jitter_s=0.1, loss=0.2, reorder=False)])
def test_a_packet_is_the_same_however_many_are_drawn(link):
    """Packet k's fate is a function of the seed and k only: a table drawn for a short
    run is the start of the one drawn for a long run."""
    short = arrivals(link, np.arange(300) * 0.01, 7, 1)
    long = arrivals(link, np.arange(3000) * 0.01, 7, 1)
    np.testing.assert_array_equal(short, long[:300])
