"""Robot-side firmware systems alone: local gravity compensation and damping, the
local-loop model the remote side uses, the impedance baseline."""

import numpy as np
import pytest

from armlab.controllers.local_loop import (
    LocalImpedance,
    LocalJointLoop,
    critical_stiffness,
    horizon_damping,
    inertia_scaled_damping,
    local_loop_model,
    robot_model,
    slowest_local_rate,
)
from armlab.models.random_arm import RandomArm
from armlab.paths.pick_place import PickPlacePath, default_path
from armlab.errors import ArmlabInputError
from armlab.models.dynamics import ArmDynamics
from armlab.models.perturb import scale_link_masses


@pytest.fixture(scope="module")
def dyn():
    return ArmDynamics("right")


def _eval(system, state, second):
    ctx = system.CreateDefaultContext()
    system.get_input_port(0).FixValue(ctx, state)
    system.get_input_port(1).FixValue(ctx, second)
    return system.get_output_port(0).Eval(ctx)


@pytest.mark.parametrize("F", [0.0, 0.1, -0.1])
def test_local_loop_adds_the_robot_models_gravity_and_damping(dyn, F):
    rm = robot_model(dyn, F)
    b = np.linspace(0.0, 0.6, 7)
    loop = LocalJointLoop(rm, b, 7)
    q = PickPlacePath().q(2.0)
    v = np.linspace(-0.4, 0.4, 7)
    u = np.linspace(1.0, -1.0, 7)
    out = _eval(loop, np.concatenate([q, v]), u)
    expect = u + rm.gravity(q) - b * v
    np.testing.assert_allclose(out, expect, rtol=0, atol=1e-12)
    if F:
        # the robot's own error scales the links' gravity only (the spring is exact)
        np.testing.assert_allclose(rm.gravity(q) - dyn.gravity(q), F * dyn.gravity_links(q),
                                   rtol=1e-10, atol=1e-10)


def test_local_loop_model_is_the_arm_without_gravity_with_the_local_damping(dyn):
    perturbed = scale_link_masses(dyn, 1.2)
    b = np.linspace(0.1, 0.7, 7)
    m = local_loop_model(perturbed, b)
    q = PickPlacePath().q(3.0)
    np.testing.assert_allclose(m.gravity(q), 0.0, atol=1e-12)
    np.testing.assert_allclose(m.mass_matrix(q), perturbed.mass_matrix(q), rtol=1e-12)
    np.testing.assert_array_equal(m.damping, b)
    assert m.options.damping and m.options.spring is None
    kept = local_loop_model(dyn, b, gravity_compensated=False)
    np.testing.assert_allclose(kept.gravity(q), dyn.gravity(q), rtol=1e-12)
    with pytest.raises(ArmlabInputError):
        local_loop_model(dyn, -b)


@pytest.mark.parametrize("rate", [5.0, 30.0])
def test_inertia_scaled_damping_gives_every_joint_the_same_rate_on_the_inertia_it_feels(
        dyn, rate):
    q = PickPlacePath().start
    b = inertia_scaled_damping(dyn, q, rate)
    np.testing.assert_allclose(np.diag(np.linalg.inv(dyn.mass_matrix(q)) @ np.diag(b)), rate,
                               rtol=1e-12)
    with pytest.raises(ArmlabInputError):
        inertia_scaled_damping(dyn, q, -1.0)


@pytest.mark.parametrize("index", [0, 3, 6, 11])
@pytest.mark.parametrize("horizon", [0.5, 1.0, 2.0])
def test_horizon_damping_puts_every_local_mode_within_the_horizon(index, horizon):
    """The rule of horizon_damping: the slowest mode of M^-1 B at the start and along
    the path reaches min(1 / D^, c / n), just (the least raise), unless the cap
    b_i <= c M_ii(q0) binds; no joint loses damping."""
    arm = ArmDynamics("right", RandomArm(index).options())
    path = default_path(arm)
    q = path.start
    poses = [path.q(t) for t in np.linspace(0.0, path.duration, 13)]
    b0 = inertia_scaled_damping(arm, q, 20.0)
    b = horizon_damping(arm, q, b0, horizon, 20.0, poses)
    cap = np.maximum(b0, 20.0 * np.diag(arm.mass_matrix(q)))
    assert np.all(b >= b0) and np.all(b <= cap * (1 + 1e-12))
    floor = min(1.0 / horizon, 20.0 / arm.n)
    slowest = min(slowest_local_rate(arm, b, p) for p in [q] + poses)
    if np.allclose(b, cap, rtol=1e-9, atol=0):
        return  # the cap binds: the most the rule gives
    assert slowest >= floor * (1 - 1e-12)
    if np.any(b > b0):  # the least raise: the floor met, not passed
        assert slowest <= floor * (1 + 1e-6)
    # at the start pose alone the Jacobi bound suffices (s <= 1)
    at_start = horizon_damping(arm, q, b0, horizon, 20.0)
    assert np.all(at_start <= np.maximum(b0, arm.n * floor * np.diag(arm.mass_matrix(q)))
                  * (1 + 1e-12))
    assert slowest_local_rate(arm, at_start, q) >= floor * (1 - 1e-12)


def test_horizon_damping_keeps_an_arm_that_already_settles_within_the_horizon(dyn):
    q = PickPlacePath().start
    b0 = inertia_scaled_damping(dyn, q, 20.0)
    assert slowest_local_rate(dyn, b0, q) > 1.0
    np.testing.assert_array_equal(horizon_damping(dyn, q, b0, 1.0, 20.0), b0)
    # D^ = 0.1 s asks 10 1/s, capped at c / n = 2.86 1/s: above Baxter's 2.5 1/s
    raised = horizon_damping(dyn, q, b0, 0.1, 20.0)
    assert np.any(raised > b0) and slowest_local_rate(dyn, raised, q) >= 20.0 / 7
    for bad in (0.0, -1.0, float("nan"), True):
        with pytest.raises(ArmlabInputError, match="horizon") as info:
            horizon_damping(dyn, q, b0, bad, 20.0)
        assert "\n" not in str(info.value)
        with pytest.raises(ArmlabInputError, match="rate"):
            horizon_damping(dyn, q, b0, 1.0, bad)


def test_impedance_is_pd_plus_gravity_plus_feedforward(dyn):
    k, b = np.full(7, 4.0), np.full(7, 0.5)
    imp = LocalImpedance(dyn, k, b)
    q, v = PickPlacePath().q(1.0), np.full(7, 0.1)
    r = np.concatenate([q + 0.01, v + 0.02, np.full(7, 0.3)])
    out = _eval(imp, np.concatenate([q, v]), r)
    expect = dyn.gravity(q) + k * 0.01 + b * 0.02 + dyn.mass_matrix(q) @ np.full(7, 0.3)
    np.testing.assert_allclose(out, expect, rtol=0, atol=1e-12)


@pytest.mark.parametrize("bad", [-0.5, float("inf")])
def test_robot_model_error_must_be_above_minus_one_and_finite(dyn, bad):
    with pytest.raises(ArmlabInputError):
        robot_model(dyn, bad - 1.0 if bad < 0 else bad)


@pytest.mark.parametrize("scheme", ["heun", "rk4"])
@pytest.mark.parametrize("rate,step", [(63.0, 0.005), (482.0, 0.02), (816.0, 0.01),
                                       (1e4, 0.02), (5.0, 0.02)])
def test_substeps_keep_the_fastest_damped_mode_contracting(scheme, rate, step):
    """The sub-step the rule picks makes the scheme's amplification of x' = -rate x a
    contraction (0 < R < 1 on the real axis), and one sub-step fewer would leave half
    the stability limit (the rule is the fewest)."""
    from armlab.controllers.local_loop import STABILITY_LIMIT, substeps_for

    m = substeps_for(rate, step, scheme)
    z = -rate * step / m
    R = 1 + z + z * z / 2 if scheme == "heun" else 1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24
    assert 0.0 < R < 1.0
    if m > 1:
        assert rate * step / (m - 1) > 0.5 * STABILITY_LIMIT[scheme]


@pytest.mark.parametrize("c", [0.0, 20.0, 7.5])
def test_critical_stiffness_makes_each_felt_inertia_critically_damped(dyn, c):
    """k = b c / 4: m s^2 + b s + k with b = c m has a double pole at c / 2."""
    q = PickPlacePath().q(1.0)
    b = inertia_scaled_damping(dyn, q, c)
    k = critical_stiffness(b, c)
    m = 1.0 / np.diag(np.linalg.inv(dyn.mass_matrix(q)))
    np.testing.assert_allclose(b * b - 4 * m * k, 0.0, atol=1e-9 * max(1.0, c) ** 2)
    np.testing.assert_allclose(k, m * c * c / 4, rtol=1e-12, atol=0)


@pytest.mark.parametrize("t,since", [(0.0, 0.0), (0.013, 0.003), (0.52, 0.0), (0.5249, 0.0049)])
def test_local_loop_holds_the_arm_on_the_reference_carried_forward(dyn, t, since):
    """tau = u + G - b qd + k (q_P + qd_P (t - t_k) - q): zero stiffness torque where
    the arm is on the carried-forward reference."""
    b = np.linspace(0.1, 0.7, 7)
    k = np.linspace(2.0, 5.0, 7)
    loop = LocalJointLoop(dyn, b, 7, stiffness=k, period=0.01)
    ctx = loop.CreateDefaultContext()
    ctx.SetTime(t)
    q = PickPlacePath().q(2.0)
    v = np.linspace(-0.4, 0.4, 7)
    u = np.linspace(1.0, -1.0, 7)
    ref = np.concatenate([q + 0.01, v])
    loop.GetInputPort("state").FixValue(ctx, np.concatenate([q, v]))
    loop.GetInputPort("torque").FixValue(ctx, u)
    loop.GetInputPort("reference").FixValue(ctx, ref)
    out = loop.GetOutputPort("actuator_torque").Eval(ctx)
    expect = u + dyn.gravity(q) - b * v + k * (0.01 + v * since)
    np.testing.assert_allclose(out, expect, rtol=0, atol=1e-9)
    with pytest.raises(ArmlabInputError, match="local stiffness"):
        LocalJointLoop(dyn, b, 7, stiffness=-k)
