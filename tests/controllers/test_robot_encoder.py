"""The robot side's firmware sensing: quantized, noisy encoders sampled at the loop
rate, filtered differencing, and the observer gain its noise allows."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput

from armlab.cli import main
from armlab.controllers.robot_encoder import (
    ENCODER_14_BIT,
    RobotEncoder,
    observer_gain_for_sensing,
    velocity_cutoff,
    velocity_noise,
)
from armlab.diagrams.delay import make_delay_diagram
from armlab.diagrams.delay_config import DelayConfig
from armlab.diagrams.delay_robot_side import RobotSensing


def _run(x, res=ENCODER_14_BIT, noise=0.0, seed=0, T=1e-3, cutoff=200.0, seconds=0.5):
    b = DiagramBuilder()
    src = b.AddSystem(ConstantVectorSource(np.asarray(x, float)))
    enc = b.AddSystem(RobotEncoder(1, T, res, noise, cutoff, seed, [x[0]]))
    b.Connect(src.get_output_port(), enc.get_input_port())
    log = LogVectorOutput(enc.get_output_port(), b, T)
    d = b.Build()
    ctx = d.CreateDefaultContext()
    enc.GetMyMutableContextFromRoot(ctx).SetDiscreteState(enc.initial_state())
    sim = Simulator(d, ctx)
    sim.AdvanceTo(seconds)
    return log.FindLog(sim.get_context()).data()


@pytest.mark.parametrize("q", [0.1234567, -1.0, 2.5e-4])
def test_readings_are_whole_counts_and_a_pose_at_rest_reads_zero_velocity(q):
    data = _run([q, 0.0])
    counts = data[0] / ENCODER_14_BIT
    np.testing.assert_allclose(counts, np.round(counts), rtol=0, atol=1e-9)
    assert abs(data[0, -1] - q) <= ENCODER_14_BIT / 2 + 1e-15
    np.testing.assert_allclose(data[1], 0.0, atol=1e-12)


def test_noise_comes_from_the_seed_and_the_tick_only():
    a, b = _run([0.3, 0.0], noise=1e-3, seed=4), _run([0.3, 0.0], noise=1e-3, seed=4)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, _run([0.3, 0.0], noise=1e-3, seed=5))


def test_the_filtered_velocitys_noise_is_what_the_rule_predicts():
    T, cutoff, res, noise = 1e-3, 200.0, ENCODER_14_BIT, 1e-4
    v = _run([0.3, 0.0], res=res, noise=noise, cutoff=cutoff, seconds=4.0)[1][200:]
    np.testing.assert_allclose(v.std(), velocity_noise(res, noise, T, cutoff), rtol=0.15)


def test_the_cutoff_is_ten_damping_rates_below_its_cap():
    assert velocity_cutoff(20.0, 1e-3) == pytest.approx(200.0)
    assert velocity_cutoff(1000.0, 1e-3) == pytest.approx(np.pi / 2e-3)
    assert velocity_cutoff(0.0, 1e-3) == pytest.approx(np.pi / 2e-3)


@pytest.mark.parametrize("sigma_v", [0.0, 1e-3, 0.05, 0.5])
def test_the_observer_gain_keeps_its_noise_inside_the_effort_share(sigma_v):
    m, tau = np.array([3.0, 0.5]), np.array([50.0, 15.0])
    k = observer_gain_for_sensing(200.0, m, tau, sigma_v)
    assert np.all(k <= 200.0) and k.shape == (2,)
    if sigma_v > 0:
        assert np.all(k * m * sigma_v <= 0.025 * tau + 1e-12)


def test_with_sensing_the_robot_side_reads_its_encoders():
    cfg = DelayConfig.of(0.5, design="robust")
    sensed = cfg.replace(robot=replace(cfg.robot, sensing=RobotSensing()))
    built = make_delay_diagram(sensed)
    assert "robot_encoder" in built.systems
    assert max(built.config["robot_sensing"]["observer_gain_1_s"]) <= 200.0
    assert "robot_encoder" not in make_delay_diagram(cfg).systems


@pytest.mark.parametrize("flags, needle", [(["--encoder-resolution", "0"], "> 0"),
                                           (["--encoder-resolution", "-1e-4"], "-0.0001"),
                                           (["--encoder-noise", "-1"], "-1"),
                                           (["--robot-rate", "0"], "--robot-rate")])
def test_bad_sensing_flags_are_one_line_exit_2(tmp_path, capsys, flags, needle):
    code = main(["delay", "run", "--delay", "1", *flags, "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and needle in err[0], err
