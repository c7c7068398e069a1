"""Plant realism systems alone: friction, saturation, the encoder sensor."""

import numpy as np
import pytest

from armlab.diagrams.delay import JointMeasurementNoise
from armlab.errors import ArmlabInputError
from armlab.models.plant_effects import EncoderSensor, JointFriction, TorqueSaturation


def _output(system, inputs, t=0.0, discrete=None):
    ctx = system.CreateDefaultContext()
    ctx.SetTime(t)
    for i, value in enumerate(inputs):
        system.get_input_port(i).FixValue(ctx, np.asarray(value, float))
    if discrete is not None:
        ctx.SetDiscreteState(np.asarray(discrete, float))
    return system.get_output_port(0).Eval(ctx)


@pytest.mark.parametrize("b, c, eps", [(0.5, 0.3, 0.01), (0.0, 0.3, 0.05), (0.7, 0.0, 0.01)])
def test_friction_is_viscous_plus_smooth_coulomb_and_opposes_motion(b, c, eps):
    v = np.array([-1.0, -0.01, -1e-4, 0.0, 1e-4, 0.02, 0.5])
    x = np.concatenate([np.linspace(-1, 1, 7), v])
    out = _output(JointFriction(7, b, c, eps), [x])
    np.testing.assert_allclose(out, -(b * v + c * np.tanh(v / eps)), rtol=0, atol=1e-15)
    assert np.all(out * v <= 0)
    assert out[3] == 0.0


@pytest.mark.parametrize("bad", [dict(viscous=-0.1, coulomb=0.0), dict(viscous=0.1, coulomb=-1),
                                 dict(viscous=0.1, coulomb=0.1, velocity_scale=0.0),
                                 dict(viscous=float("nan"), coulomb=0.1)])
def test_friction_rejects_bad_values(bad):
    with pytest.raises(ArmlabInputError):
        JointFriction(7, **bad)


def test_saturation_clamps_at_the_limits():
    lim = np.array([50.0, 100.0, 50.0, 50.0, 15.0, 15.0, 15.0])
    u = np.array([60.0, -120.0, 10.0, -50.0, 15.1, -3.0, 0.0])
    out = _output(TorqueSaturation(lim), [u])
    np.testing.assert_array_equal(out, [50.0, -100.0, 10.0, -50.0, 15.0, -3.0, 0.0])
    with pytest.raises(ArmlabInputError):
        TorqueSaturation([1.0, 0.0])


@pytest.mark.parametrize("k", [0, 1, 7])
def test_encoder_without_quantization_reports_what_the_noise_system_reports(k):
    T, sigma, seed = 0.01, 1e-3, 3
    x = np.concatenate([np.linspace(0.1, 0.7, 7), np.linspace(-0.2, 0.2, 7)])
    enc = EncoderSensor(7, T, 0.0, sigma, seed)
    prev = enc.angle_noise(k - 1)  # what the update at t_{k-1} stored
    out = _output(enc, [x], t=k * T, discrete=prev)
    ref = _output(JointMeasurementNoise(7, sigma, T, seed), [x], t=k * T)
    np.testing.assert_allclose(out, ref, rtol=0, atol=1e-15)


@pytest.mark.parametrize("res", [1e-3, 3.8e-4])
def test_encoder_quantizes_angles_and_differences_its_reading_errors(res):
    T = 0.01
    q = np.array([0.12345, -0.5, 1.0000001, 0.3, -0.77777, 0.0, 2.0])
    v = np.full(7, 0.1)
    enc = EncoderSensor(7, T, res, 0.0, 0)
    prev = np.full(7, 1e-4)
    out = _output(enc, [np.concatenate([q, v])], t=0.05, discrete=prev)
    np.testing.assert_allclose(out[:7] / res, np.round(out[:7] / res), rtol=0, atol=1e-9)
    assert np.abs(out[:7] - q).max() <= 0.5 * res + 1e-15
    np.testing.assert_allclose(out[7:], v + ((out[:7] - q) - prev) / T, rtol=0, atol=1e-12)
