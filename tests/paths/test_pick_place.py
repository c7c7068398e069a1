"""The desired path: task targets by FK, Assumption 1, joint limits, obstacle clearance."""

import math

import numpy as np
import pytest

from armlab.paths.pick_place import (
    DURATION,
    OBSTACLE_MAX,
    OBSTACLE_MIN,
    WAYPOINT_TIMES,
    WAYPOINTS,
    PickPlacePath,
    obstacle_clearance,
    solve_waypoints,
    waypoint_targets,
)
from armlab.models.kinematics import ArmChainFK

PATH = PickPlacePath()
T = np.linspace(0.0, DURATION, 1201)
Q, V, A = PATH.sample_many(T)


def test_waypoints_reach_their_targets():
    X = ArmChainFK("right", "gripper").poses(WAYPOINTS)
    for (p, yaw), pose in zip(waypoint_targets(), X):
        np.testing.assert_allclose(pose[:3, 3], p, atol=5e-3)
        assert pose[2, 2] < -math.cos(math.radians(3))  # gripper z axis down within 3 deg
        assert abs(math.remainder(math.atan2(pose[1, 0], pose[0, 0]) - yaw, 2 * math.pi)) \
            < math.radians(5)


def test_stored_waypoints_are_the_ik_solution():
    np.testing.assert_allclose(solve_waypoints(), WAYPOINTS, atol=2e-3)


def test_path_passes_the_waypoints_at_their_times():
    for t, w in zip(WAYPOINT_TIMES, WAYPOINTS):
        np.testing.assert_allclose(PATH.q(t), w, atol=1e-12)


def test_assumption_1_bounded_and_at_rest_at_both_ends():
    for t in (0.0, DURATION, -1.0, DURATION + 1.0):
        s = PATH.sample(t)
        np.testing.assert_allclose(s.v, 0.0, atol=1e-12)
        np.testing.assert_allclose(s.a, 0.0, atol=1e-10)
    assert np.all(np.isfinite(V)) and np.all(np.isfinite(A))
    assert np.abs(V).max() < 1.0      # rad/s, Baxter's limits are 1.5-4
    assert np.abs(A).max() < 2.0      # rad/s^2


def test_derivatives_are_those_of_q():
    h = 1e-5
    for t in (0.7, 2.2, 3.9, 5.1):
        fd_v = (PATH.q(t + h) - PATH.q(t - h)) / (2 * h)
        fd_a = (PATH.sample(t + h).v - PATH.sample(t - h).v) / (2 * h)
        np.testing.assert_allclose(PATH.sample(t).v, fd_v, atol=1e-7)
        np.testing.assert_allclose(PATH.sample(t).a, fd_a, atol=1e-6)


def test_within_joint_limits():
    fk = ArmChainFK("right")
    assert np.all(Q >= fk.lower + 0.1) and np.all(Q <= fk.upper - 0.1)


def test_clears_the_obstacle_and_passes_over_it():
    assert obstacle_clearance(Q).min() > 0.05
    g = ArmChainFK("right").positions(Q)
    over = (g[:, 1] > OBSTACLE_MIN[1]) & (g[:, 1] < OBSTACLE_MAX[1])
    assert over.any()
    assert g[over, 2].min() > OBSTACLE_MAX[2] + 0.1  # the gripper goes over, not around


def test_clearance_detects_a_collision():
    # a configuration with the gripper inside the block
    from scipy.optimize import least_squares

    fk = ArmChainFK("right")
    target = 0.5 * (OBSTACLE_MIN + OBSTACLE_MAX)
    sol = least_squares(lambda q: fk.position(q) - target, WAYPOINTS[2],
                        bounds=(fk.lower, fk.upper))
    assert obstacle_clearance(sol.x[None])[0] < 0


@pytest.mark.parametrize("times", [(0, 1, 2), (0.0, 3.0, 2.0, 4.5, 6.0)])
def test_bad_waypoint_times(times):
    with pytest.raises(ValueError, match="waypoint times"):
        PickPlacePath(WAYPOINTS, waypoint_times=times)
