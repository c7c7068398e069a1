"""The network part of the delayed loop: the robot's playout buffer turns a jittered
link into the constant, known delay the predictor compensates; lost packets are
covered by plans or held; the clock offset is estimated; bad settings are refused."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from armlab.cli import main
from armlab.diagrams.delay import make_delay_diagram
from armlab.diagrams.delay_config import DelayConfig
from armlab.diagrams.delay_parts import Network
from armlab.simulation.delay import simulate_delay
from armlab.diagrams.delay_scenario import dump_scenario, load_scenario
from armlab.models.network import Link


def _with(cfg: DelayConfig, **net) -> DelayConfig:
    return cfg.replace(timing=replace(cfg.timing, network=Network(**net)))


@pytest.mark.parametrize("output_delay", [0.0, 0.1])
def test_an_ideal_network_on_the_control_clock_is_the_fixed_delay_line(output_delay):
    base = DelayConfig.of(0.5, design="robust", output_delay=output_delay)
    fixed = simulate_delay(make_delay_diagram(base), 1.2)
    cfg = _with(base, up=Link(0.05), down=Link(0.05), estimate=False, tick=0.01)
    net = simulate_delay(make_delay_diagram(cfg), 1.2)
    np.testing.assert_array_equal(net.x, fixed.x)


def test_the_impedance_baseline_over_an_ideal_network_is_its_fixed_line():
    base = DelayConfig.of(0.5, design="impedance")
    fixed = simulate_delay(make_delay_diagram(base), 1.2)
    cfg = _with(base, up=Link(0.05), down=Link(0.05), estimate=False, tick=0.01)
    net = simulate_delay(make_delay_diagram(cfg), 1.2)
    np.testing.assert_array_equal(net.x, fixed.x)


def test_the_impedance_baseline_holds_its_last_reference_when_packets_are_lost():
    """Lost reference packets: the robot's impedance keeps the last position it got (a
    position cannot ramp to zero), so the arm stays on the path within the baseline's
    own lag."""
    base = DelayConfig.of(0.5, design="impedance")
    fixed = simulate_delay(make_delay_diagram(base), 3.0)
    cfg = _with(base, up=Link(0.05, loss=0.3), down=Link(0.05), estimate=False, tick=0.01,
                seed=2, underrun="ramp")
    built = make_delay_diagram(cfg)
    lossy = simulate_delay(built, 3.0)
    n = fixed.q_des.shape[1]
    err_fixed = np.abs(fixed.q_des - fixed.x[:, :n]).max()
    err_lossy = np.abs(lossy.q_des - lossy.x[:, :n]).max()
    assert built.config["network"]["lost_packets"] > 0
    assert lossy.outcome.status == "ok"
    # a lost slot holds the reference 10 ms older: the error grows by at most what the
    # path moves in a few periods, far from the 1.5 rad of a reference ramped to zero
    assert err_lossy < err_fixed + 0.05, (err_lossy, err_fixed)


def _applied_vs_sent(cfg, duration=1.5):
    """(applied, sent D earlier): the seed design, whose actuators take the line's
    output as it is (no robot-side loop)."""
    built = make_delay_diagram(cfg)
    run = simulate_delay(built, duration)
    N = cfg.timing.steps
    return run.applied[N:], run.commanded[:run.commanded.shape[0] - N], built.config["network"]


def test_the_playout_buffer_makes_a_jittered_link_a_constant_delay():
    """Jitter up to 0.35 s under a 0.5 s playout: every command acts exactly D later."""
    cfg = _with(DelayConfig.of(0.5), up=Link(0.05, "uniform", 0.3),
                down=Link(0.05, "uniform", 0.3), estimate=False, tick=0.01, seed=3)
    applied, sent, record = _applied_vs_sent(cfg)
    np.testing.assert_array_equal(applied, sent)
    assert record["late_packets"] == record["lost_packets"] == record["underrun_slots"] == 0


@pytest.mark.parametrize("plan", [1, 5])
def test_lost_packets_are_covered_by_the_plan_or_held(plan):
    cfg = _with(DelayConfig.of(0.5), up=Link(0.05, loss=0.3),
                estimate=False, tick=0.01, seed=1, plan=plan)
    applied, sent, record = _applied_vs_sent(cfg)
    differs = np.any(applied != sent, axis=1)
    assert record["lost_packets"] > 0
    assert differs.any()
    # a slot is served by an earlier packet (its hold plan) or held: never by a later one
    if plan == 1:
        assert record["underrun_slots"] == record["lost_packets"]
    else:
        assert record["underrun_slots"] < record["lost_packets"] / 10


def test_an_unknown_clock_offset_is_estimated_before_the_motion():
    cfg = _with(DelayConfig.of(0.5, design="robust"), up=Link(0.05, "uniform", 0.1),
                down=Link(0.05, "uniform", 0.1), clock_offset=1234.5, seed=2)
    record = make_delay_diagram(cfg).config["network"]
    # symmetric links: the error is at most half the jitter width (0.1 s)
    assert record["offset_error_at_start_s"] <= 0.05
    assert record["offset_error_s"] <= 0.05


def test_a_scenario_with_a_network_loads_back(tmp_path):
    cfg = _with(DelayConfig.of(1.0, design="robust"), up=Link(0.2, "gamma", 0.05, loss=0.05),
                down=Link(0.1), clock_offset=3.0, plan=4)
    back = load_scenario(dump_scenario(cfg, tmp_path / "s.yaml"))
    assert back.timing.network == cfg.timing.network


@pytest.mark.parametrize("flags, needle", [
    (["--network-latency", "0.2", "--delay", "0.1"], "minimum delay 0.2"),
    (["--delay", "1", "--loss", "1"], "--loss"),
    (["--delay", "1", "--jitter", "uniform", "--jitter-width", "-0.1"], "-0.1"),
    (["--delay", "1", "--burst", "0.1,0"], "burst exit"),
    (["--delay", "1", "--robot-tick", "0.003"], "0.003"),
])
def test_bad_network_settings_are_one_line_exit_2(tmp_path, capsys, flags, needle):
    code = main(["delay", "run", *flags, "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and needle in err[0], err


@pytest.mark.parametrize("duration", [1.2, 7.0])
def test_the_record_counts_the_runs_packets(duration):
    """``run_delay`` draws the network's tables for the run, so the record's counts
    (lost, late, uncovered slots) are the run's, not those of a longer table."""
    from armlab.experiments.delay_run import network_for_run

    cfg = _with(DelayConfig.of(0.5, design="robust"), up=Link(0.05, loss=0.1))
    assert cfg.timing.network.horizon != duration
    assert network_for_run(cfg, duration).timing.network.horizon == duration
    plain = DelayConfig.of(0.5, design="robust")
    assert network_for_run(plain, duration) is plain


# --- plans along the path ---------------------------------------------------------------


def test_a_line_serves_a_later_slot_with_the_feed_forward_advanced():
    """Slot s served by slot k's packet: value_k + plan_s - plan_k along the path, value_k
    itself when held; a slot served by its own packet is its value, bit for bit."""
    from armlab.controllers.network_line import ScheduledLine

    source, slot = np.array([-1, 0, 0, 2, -2]), np.array([-1, 0, 1, 2, 3])
    plan = np.array([[1.0, -2.0], [4.0, 0.5], [9.0, 3.0], [16.0, 7.0]])
    values = [np.array([0.25, 0.75]), np.array([-1.0, 2.0]), np.array([3.0, 5.0])]
    outs = {}
    for name, kw in (("path", dict(plan=plan, slot=slot)), ("hold", {})):
        line = ScheduledLine(2, 0.01, 0.01, source, np.ones(5), np.zeros(2), ring=4,
                             shift=0, **kw)
        x, outs[name] = line.initial_state(), []
        for j in range(5):
            x = line.advance(x, values[j] if line.records(x) and j < 3 else None)
            outs[name].append(line.output_of(x).copy())
    path, hold = outs["path"], outs["hold"]
    np.testing.assert_array_equal(path[0], np.zeros(2))  # before the first slot
    np.testing.assert_array_equal(path[1], values[0])  # its own packet
    np.testing.assert_allclose(path[2], values[0] + plan[1] - plan[0], rtol=0, atol=1e-15)
    np.testing.assert_array_equal(hold[2], values[0])
    np.testing.assert_array_equal(path[3], values[2])
    np.testing.assert_array_equal(path[4], path[3])  # dry: hold


def test_commands_covered_by_a_plan_along_the_path_carry_kappas_feed_forward():
    """The seed design over a lossy link (its actuators take the line's output as it
    is): a slot covered by an earlier packet acts with that packet's command plus the
    change of kappa's feed-forward along the path between the two slots; the held plan
    acts with the command itself."""
    cfg = _with(DelayConfig.of(0.5), up=Link(0.05, loss=0.3), estimate=False, tick=0.01,
                seed=1, plan=5)
    built = make_delay_diagram(cfg)
    run = simulate_delay(built, 1.5)
    line, N = built.systems["delay"], cfg.timing.steps
    S = run.commanded.shape[0] - N
    src, due, plan = line._source[N:N + S], line._slot[N:N + S], line._plan
    assert np.array_equal(due, np.arange(S)), "known clock: slot s is due at tick N + s"
    covered = (src >= 0) & (src != due)
    assert covered.sum() > 10
    applied, sent = run.applied[N:N + S], run.commanded[:S]
    expect = sent[src[covered]] + plan[due[covered]] - plan[src[covered]]
    np.testing.assert_allclose(applied[covered], expect, rtol=0, atol=1e-9)
    own = src == due
    np.testing.assert_array_equal(applied[own], sent[own])
    # the feed-forward moves along the path: the plan is not a held copy
    assert np.abs(plan[due[covered]] - plan[src[covered]]).max() > 1e-3


def test_the_impedance_baseline_follows_the_path_through_lost_packets():
    """The baseline's reference is the path itself, so a plan along it covers a lost
    packet exactly: wherever every slot is covered, the lossy run is the lossless one
    to rounding."""
    base = DelayConfig.of(0.5, design="impedance")
    ideal = simulate_delay(make_delay_diagram(
        _with(base, up=Link(0.05), down=Link(0.05), estimate=False, tick=0.01)), 2.0)
    built = make_delay_diagram(_with(base, up=Link(0.05, loss=0.2), down=Link(0.05),
                                     estimate=False, tick=0.01, seed=2, plan=8))
    lossy = simulate_delay(built, 2.0)
    record = built.config["network"]
    assert record["lost_packets"] > 20 and record["underrun_slots"] == 0, record
    np.testing.assert_allclose(lossy.x, ideal.x, rtol=0, atol=1e-9)


def _first_lost_seed(link: Link, period: float) -> int:
    """The smallest network seed whose first command packet (slot 0) is lost and whose
    last packet before the motion arrives."""
    from armlab.controllers.network_schedule import UP
    from armlab.models.network import arrivals

    send = np.array([-period, 0.0])
    return next(s for s in range(1000)
                if np.isfinite(arrivals(link, send, s, UP)[0])
                and not np.isfinite(arrivals(link, send, s, UP)[1]))


@pytest.mark.parametrize("plan", [1, 2])
def test_the_packets_before_the_motion_cover_the_first_slots(plan):
    """The echoes sent before t = 0 carry the remote's command then (the line's initial
    value): with a plan of 2 or more a lost first packet is covered by them, not counted
    as the buffer running dry."""
    from armlab.controllers.network_schedule import clock_sync, command_schedule

    link, T = Link(0.05, loss=0.3), 0.01
    seed = _first_lost_seed(link, T)
    sync = clock_sync(link, link, T, 0.0, 1.0, 1.0, seed)
    table = command_schedule(link, T, T, 0.5, sync, plan, "hold", 0.1, 1.0, seed, 1.0)
    first = int(np.argmax(table.slot == 0))
    assert table.source[first] == (-2 if plan == 1 else -1)
    assert table.stats["lost_packets"] >= 1


@pytest.mark.parametrize("plan, dry", [(5, True), (20, False)])
def test_a_plan_of_the_robots_command_timeout_never_runs_dry_at_5_percent_loss(plan, dry):
    """The realistic box's link (0.2 s latency, 0.2 s uniform jitter, 5 % loss plus
    Gilbert-Elliott bursts, 1 s playout), 7 s runs over 100 network seeds: a plan of
    20 slots (0.2 s, Baxter's command timeout) leaves no slot uncovered in any of them;
    one of 5 does in some (bursts longer than 5 packets)."""
    from armlab.controllers.network_schedule import clock_sync, command_schedule

    link, T, H = Link(0.2, "uniform", 0.2, loss=0.05, burst_enter=0.01, burst_leave=0.5), \
        0.01, 7.0
    dry_runs = 0
    for seed in range(100):
        sync = clock_sync(link, link, T, 2.5, 1.0, H, seed)
        table = command_schedule(link, T, 0.001, 1.0, sync, plan, "hold", 0.1, H, seed, 1.0)
        dry_runs += table.stats["underrun_slots"] > 0
    assert (dry_runs > 0) == dry, dry_runs
