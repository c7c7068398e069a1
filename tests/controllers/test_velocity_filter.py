"""The drive's velocity filter: the phase-margin rule, its noise gain, and the compiled
loop's filter against the reference recursion."""

import math

import numpy as np
import pytest

from armlab.controllers.computed_torque import TrackingGains3
from armlab.controllers.velocity_filter import (
    PHASE_MARGIN_FLOOR_DEG,
    VelocityFilter,
    cutoff_for_phase_margin,
    drive_filter,
    loop_phase_margin,
)
from armlab.diagrams.executed_motion import ExecutedMotion, TrackingConfig
from armlab.errors import ArmlabInputError
from armlab.models.realistic_plant import PlantConfig
from armlab.optimization.trajectory import seed_trajectory


def _gains(rate):
    g = TrackingGains3.of_rate(rate, True, 1)
    return float(g.kp[0]), float(g.kd[0]), float(g.ki[0])


def _continuous_margin(kp, kd, ki):
    """Phase margin of L(s) = (kd s^2 + kp s + ki) / s^3, found on a dense grid (an
    independent reference for the sampled loop as T -> 0)."""
    w = np.geomspace(1.0, 1e5, 400001)
    s = 1j * w
    L = (kd * s * s + kp * s + ki) / s ** 3
    i = int(np.argmin(np.abs(np.abs(L) - 1.0)))
    return 180.0 + math.degrees(np.angle(L[i]))


@pytest.mark.parametrize("rate", [40.0, 80.0])
def test_sampled_margin_tends_to_the_continuous_one(rate):
    kp, kd, ki = _gains(rate)
    pm = loop_phase_margin(kp, kd, ki, 1e-6)[1]
    assert pm == pytest.approx(_continuous_margin(kp, kd, ki), abs=0.05)


def test_hold_costs_the_sampled_loop_margin():
    """At a = 80 1/s and 1 kHz the zero-order hold's half-period delay takes about
    w_c T / 2 of the continuous margin."""
    kp, kd, ki = _gains(80.0)
    wc, pm = loop_phase_margin(kp, kd, ki, 1e-3)
    assert pm == pytest.approx(_continuous_margin(kp, kd, ki) - math.degrees(wc * 1e-3 / 2),
                               abs=1.0)


@pytest.mark.parametrize("rate, order", [(40.0, 1), (80.0, 1), (80.0, 2)])
def test_cutoff_leaves_the_floor_margin_and_no_lower_one_does(rate, order):
    kp, kd, ki = _gains(rate)
    f = drive_filter(kp, kd, ki, 1e-3, order)
    assert loop_phase_margin(kp, kd, ki, 1e-3, f)[1] == pytest.approx(PHASE_MARGIN_FLOOR_DEG,
                                                                     abs=1e-6)
    lower = VelocityFilter(0.95 * f.cutoff, 1e-3, order)
    higher = VelocityFilter(1.05 * f.cutoff, 1e-3, order)
    assert loop_phase_margin(kp, kd, ki, 1e-3, lower)[1] < PHASE_MARGIN_FLOOR_DEG
    assert loop_phase_margin(kp, kd, ki, 1e-3, higher)[1] > PHASE_MARGIN_FLOOR_DEG


def test_no_room_for_a_filter_is_one_line():
    kp, kd, ki = _gains(80.0)
    with pytest.raises(ArmlabInputError) as err:
        cutoff_for_phase_margin(kp, kd, ki, 1e-3, 1, 80.0)
    assert "80.0" in str(err.value) and "\n" not in str(err.value)


@pytest.mark.parametrize("kw, named", [({"order": 3}, "3"), ({"cutoff": -1.0}, "-1.0"),
                                       ({"cutoff": float("nan")}, "nan")])
def test_bad_filter_is_one_line(kw, named):
    with pytest.raises(ArmlabInputError) as err:
        VelocityFilter(**{"cutoff": 100.0, "period": 1e-3, **kw})
    assert named in str(err.value) and "\n" not in str(err.value)


@pytest.mark.parametrize("order", [1, 2])
def test_noise_gain_is_what_white_noise_comes_out_with(order):
    """The closed form against 200 000 filtered samples of unit white noise (the
    sample deviation's own spread is ~0.3 % here)."""
    f = VelocityFilter(490.0, 1e-3, order)
    x = np.random.default_rng([7, order]).standard_normal((200_000, 1))
    y = f.apply(x)[1000:]   # past the start-up from rest
    assert float(y.std()) == pytest.approx(f.noise_gain(), rel=0.015)


@pytest.mark.parametrize("order", [1, 2])
def test_filter_has_unit_dc_gain_and_the_response_of_its_recursion(order):
    f = VelocityFilter(300.0, 1e-3, order)
    assert abs(f.response(1.0 + 0j)) == pytest.approx(1.0, rel=1e-12)
    w = 200.0
    k = np.arange(6000)
    y = f.apply(np.cos(w * 1e-3 * k)[:, None])[3000:, 0]
    H = f.response(np.exp(1j * w * 1e-3))
    expected = np.real(H * np.exp(1j * w * 1e-3 * k[3000:]))
    np.testing.assert_allclose(y, expected, atol=1e-9)


@pytest.mark.parametrize("order", [1, 2])
def test_compiled_loop_reads_the_velocity_through_the_reference_filter(order):
    """The velocity the compiled law read, logged, is VelocityFilter.apply of the
    measured one (the same recursion, to rounding)."""
    motion = ExecutedMotion(PlantConfig(viscous=0.5, coulomb=0.3, noise=0.01),
                            TrackingConfig(filter_order=order), duration=0.5)
    r = motion.run(seed_trajectory().B, record=True)
    assert motion.velocity_filter.order == order
    ref = motion.velocity_filter.apply(r.logs["qd_measured"])
    np.testing.assert_allclose(r.logs["qd_law"], ref, rtol=1e-12, atol=1e-15)
    assert np.max(np.abs(r.logs["qd_law"] - r.logs["qd_measured"])) > 1e-3  # it filters


@pytest.mark.parametrize("cfg", [PlantConfig(viscous=0.5, coulomb=0.3),
                                 PlantConfig(viscous=0.5, coulomb=0.3, noise=0.01)],
                         ids=["clean", "noisy-order-0"])
def test_no_filter_without_noise_or_at_order_zero(cfg):
    order = 1 if cfg.noise == 0.0 else 0
    motion = ExecutedMotion(cfg, TrackingConfig(filter_order=order), duration=0.2)
    r = motion.run(seed_trajectory().B, record=True)
    assert motion.velocity_filter is None
    np.testing.assert_array_equal(r.logs["qd_law"], r.logs["qd_measured"])
