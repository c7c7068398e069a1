"""The S-curve family (2.9), Tables 2.5-2.6, bounds (2.15)-(2.16), normalization (2.25)."""

import numpy as np
import pytest

from armlab.errors import ArmlabInputError
from armlab.optimization.trajectory import (
    B_MAX,
    B_MIN,
    TABLE_2_5,
    TABLE_2_6,
    SCurve,
    check_B,
    denormalize,
    normalize,
    sample_times,
    seed_trajectory,
)

INITIAL = np.array(TABLE_2_5["initial_deg"])
END = np.array(TABLE_2_5["end_deg"])


def test_table_2_6_has_A_end_minus_initial_and_D_initial_unlike_2_10_2_11():
    A, D = np.array(TABLE_2_6["A_deg"]), np.array(TABLE_2_6["D_deg"])
    assert np.allclose(D, INITIAL, atol=0)  # D is the initial point (Table 2.5) ...
    ok = np.abs(A - (END - INITIAL)) < 5e-5  # ... and A is end - initial
    assert ok.tolist() == [True, True, True, True, True, False, True]
    # W1 is a slip of 0.5 degrees in Table 2.6: -55.9970 for -55.4970
    assert A[5] - (END[5] - INITIAL[5]) == pytest.approx(-0.5, abs=1e-9)
    # (2.10)-(2.11) as printed (A = initial, D = end - initial) would start each joint at
    # end - initial, not at the initial point
    printed_start = (END - INITIAL)  # theta(0) = D under (2.11)
    assert np.all(np.abs(printed_start - INITIAL) > 1.0)


@pytest.mark.parametrize("source", ["table_2_5", "table_2_6"])
def test_nominal_trajectory_starts_and_ends_at_table_2_5(source):
    traj = seed_trajectory(source)
    t = sample_times()
    s = traj.evaluate(t)
    assert np.degrees(s["q"][:, 0]) == pytest.approx(INITIAL, abs=1e-12)
    end_err = np.abs(np.degrees(s["q"][:, -1]) - END)
    if source == "table_2_5":
        assert end_err.max() < 1e-3
    else:
        assert end_err[5] == pytest.approx(0.5, abs=1e-3)
    assert np.all(s["qd"][:, 0] == 0) and np.all(s["qdd"][:, 0] == 0)
    lo = np.array([r[0] for r in TABLE_2_5["range_deg"]])
    hi = np.array([r[1] for r in TABLE_2_5["range_deg"]])
    qdeg = np.degrees(s["q"])
    assert np.all(qdeg.min(axis=1) >= lo) and np.all(qdeg.max(axis=1) <= hi)


@pytest.mark.parametrize("seed", range(4))
def test_time_and_B_derivatives_are_exact(seed):
    rng = np.random.default_rng(seed)
    traj = seed_trajectory()
    B = rng.uniform(B_MIN, B_MAX)
    t = np.linspace(0.05, 8.0, 60)
    s = traj.evaluate(t, B, derivatives=True, jerk=True)
    h = 1e-6
    ph = traj.evaluate(t + h, B)
    mh = traj.evaluate(t - h, B)
    for low, high in (("q", "qd"), ("qd", "qdd"), ("qdd", "qddd")):
        num = (ph[low] - mh[low]) / (2 * h)
        scale = np.abs(s[high]).max() + 1e-12
        assert np.abs(num - s[high]).max() / scale < 1e-6, (low, high)
    for j in range(7):
        hb = 1e-9
        e = np.zeros(7)
        e[j] = hb
        p, m = traj.evaluate(t, B + e), traj.evaluate(t, B - e)
        for key in ("q", "qd", "qdd"):
            num = (p[key][j] - m[key][j]) / (2 * hb)
            ana = s[f"d{key}_dB"][j]
            assert np.abs(num - ana).max() <= 1e-5 * (np.abs(ana).max() + 1e-9), (j, key)
            # joint j's B moves joint j only
            others = [i for i in range(7) if i != j]
            assert np.array_equal(p[key][others], m[key][others])


def test_batched_B_rows_match_single_evaluation():
    traj = seed_trajectory()
    t = sample_times(50, 0.1)
    Bs = np.stack([B_MIN, B_MAX, traj.B])
    out = traj.evaluate(t, Bs)
    for r in range(3):
        assert np.array_equal(out["q"][r], traj.evaluate(t, Bs[r])["q"])


def test_bounds_and_normalization():
    traj = seed_trajectory()
    assert np.all(B_MIN < traj.B) and np.all(traj.B < B_MAX)
    assert normalize(B_MIN)[0] == pytest.approx(68.0)
    assert np.allclose(denormalize(normalize(traj.B)), traj.B, rtol=1e-15)
    check_B(B_MIN)
    check_B(B_MAX)


def test_seed_table_2_7_ga_optimum_violates_its_own_bounds():
    """Table 2.7's GA B for E0 (0.1400) and W0 (0.1398) exceed B_max (2.16)."""
    ga = np.array([0.00703, 0.00700, 0.1400, 0.00700, 0.1398, 0.0650, 0.1212])
    es = np.array([0.0078, 0.0071, 0.1354, 0.00703, 0.1306, 0.0703, 0.1222])
    check_B(es)
    over = np.flatnonzero(ga > B_MAX).tolist()
    assert over == [2, 4]
    with pytest.raises(ArmlabInputError, match=r"B\[2\] \(E0\)"):
        check_B(ga)


@pytest.mark.parametrize("bad, match", [
    ([0.01] * 6, "7 entries"),
    ([0.01] * 6 + [float("nan")], "finite"),
    (list(B_MIN[:6]) + [1.0], r"B\[6\] \(W2\) = 1.0 is outside"),
    (list(B_MIN[:6]) + [-1.0], "must be > 0"),
])
def test_bad_B_is_one_line_naming_the_value(bad, match):
    with pytest.raises(ArmlabInputError, match=match):
        check_B(bad)


def test_bad_samples_and_shapes():
    with pytest.raises(ArmlabInputError, match="N must be a positive integer"):
        sample_times(0)
    with pytest.raises(ArmlabInputError, match="dt must be a positive"):
        sample_times(10, -0.01)
    with pytest.raises(ArmlabInputError, match="C"):
        SCurve(np.ones(7), np.ones(7), np.ones(7), np.zeros(7))
    with pytest.raises(ArmlabInputError, match="a_source"):
        seed_trajectory("table_9")


def test_settle_time_and_velocity_bound_are_exact():
    traj = seed_trajectory()
    tol = np.radians(0.1)
    ts = traj.settle_time(tol)
    s = traj.evaluate(ts)
    err = np.abs(np.diag(s["q"]) - traj.end)
    assert err == pytest.approx(np.full(7, tol), rel=1e-9)
    vmax = np.full(7, 1.5)
    Bv = traj.velocity_limit_bound(vmax)
    t = np.linspace(0, 8, 200001)
    peak = np.abs(traj.evaluate(t, Bv)["qd"]).max(axis=1)
    assert peak == pytest.approx(vmax, rel=1e-6)
