"""The desired path of Chapter 3: a 6 s pick-and-place motion over an obstacle.

The seed shows the task (Figs. 3.1-3.2, 3.5) but gives no numbers, so this is our
choice, made on task grounds and checked by forward kinematics:

* The right arm picks an object from a table at A = (0.75, -0.55, -0.05) m and
  places it at B = (0.75, 0.05, -0.05) m (base frame, gripper pointing down), 0.6 m
  apart; the table top is at z = -0.10 m.
* A 0.30 x 0.20 x 0.25 m block stands between them on the table
  (:data:`OBSTACLE_MIN`/:data:`OBSTACLE_MAX`), so the gripper must rise, pass over it,
  and come down.
* Five joint-space waypoints (pick, above A, over the block, above B, place) were
  found once by inverse kinematics (:func:`solve_waypoints`, least squares on
  :class:`armlab.models.kinematics.ArmChainFK` with the gripper's z axis down and a
  pull towards Baxter's "neutral" posture, joints kept 0.2 rad inside their limits)
  and are stored below, rounded to 1e-4 rad, so that the path does not change with a
  SciPy release. ``python -m armlab.paths.pick_place`` recomputes them.
* The path is a clamped quintic B-spline (Drake ``BsplineTrajectory``, order 6, uniform
  knots on [0, 6] s). Its first and last three control points are the pick and place
  poses, so it starts and ends at rest with zero acceleration; the three interior
  control points are solved (a 3 x 3 linear system per joint) so that it passes
  through the three via poses at t = 1.5, 3.0, 4.5 s. q_des is C^4 and q_des, its
  velocity and acceleration are bounded (Assumption 1). Between waypoints the arm is
  wherever the spline takes it, so clearance is checked along the whole path:
  :func:`obstacle_clearance` samples every link of the arm by FK.

Before t = 0 and after t = T the path holds its end poses with zero velocity and
acceleration.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.math import BsplineBasis, KnotVectorType
from pydrake.trajectories import BsplineTrajectory

from armlab.errors import ArmlabInputError
from armlab.paths import DesiredSample
from armlab.models.kinematics import ArmChainFK
from armlab.validation import positive_float

#: Pick and place points of the gripper endpoint, base frame, m.
PICK_POINT = np.array([0.75, -0.55, -0.05])
PLACE_POINT = np.array([0.75, 0.05, -0.05])
#: Gripper heights (base-frame z) above the pick/place points and over the block, m.
LIFT_Z = 0.25
OVER_Z = 0.35
#: The block on the table (axis-aligned box, base frame), m.
OBSTACLE_MIN = np.array([0.60, -0.35, -0.10])
OBSTACLE_MAX = np.array([0.90, -0.15, 0.15])
#: Radius of the arm's links used in the clearance check, m: the lower forearm and
#: wrist collision cylinders of the manufacturer's URDF are 0.06-0.07 m wide.
LINK_RADIUS = 0.07
#: Yaw of the gripper's x axis at pick and place, rad: the object is put down turned
#: by 90 degrees about the vertical, which makes the wrist roll W2 take part.
PICK_YAW = math.radians(160.0)
PLACE_YAW = math.radians(250.0)
#: Times at which the path passes the five waypoints, s.
WAYPOINT_TIMES = (0.0, 1.5, 3.0, 4.5, 6.0)
#: Nominal posture the IK is pulled towards (Baxter's "neutral" pose), rad.
NEUTRAL_POSTURE = np.array([0.0, -0.55, 0.0, 0.75, 0.0, 1.26, 0.0])
#: Duration of the motion, s.
DURATION = 6.0

#: Waypoints S0...W2 (rad): pick, above A, over the block, above B, place; output of
#: :func:`solve_waypoints` rounded to 1e-4.
WAYPOINTS = np.array([
    [0.3505, -0.2392, 0.0716, 0.8240, -0.0808, 0.9903, -0.0241],
    [0.2926, -0.7360, 0.1833, 0.9625, -0.1378, 1.3565, -0.3791],
    [0.5733, -0.9796, 0.3810, 1.1574, -0.2068, 1.4330, -0.2950],
    [1.0329, -0.6934, 0.3625, 0.9200, -0.2767, 1.3845, -0.2883],
    [1.0797, -0.2049, 0.2948, 0.7891, -0.3400, 1.0205, -0.6765],
])

#: Frames along the chain whose connecting segments stand for the arm's links.
CHAIN_FRAMES = ("upper_shoulder", "lower_shoulder", "upper_elbow", "lower_elbow",
                "upper_forearm", "lower_forearm", "wrist", "hand", "gripper")


def waypoint_targets() -> list[tuple[np.ndarray, float]]:
    """Gripper (position, yaw) the five waypoints are solved for; yaw turns evenly."""
    def at(p, z):
        return np.array([p[0], p[1], z])

    over = at(0.5 * (PICK_POINT + PLACE_POINT), OVER_Z)
    points = [PICK_POINT, at(PICK_POINT, LIFT_Z), over, at(PLACE_POINT, LIFT_Z), PLACE_POINT]
    yaws = np.linspace(PICK_YAW, PLACE_YAW, len(points))
    return list(zip(points, yaws))


def solve_waypoints(arm: str = "right") -> np.ndarray:
    """Inverse kinematics of :func:`waypoint_targets` (gripper down), as stored above."""
    from scipy.optimize import least_squares


    fk = ArmChainFK(arm, "gripper")
    lo, hi = fk.lower + 0.2, fk.upper - 0.2
    down = np.array([0.0, 0.0, -1.0])
    out = []
    for p, yaw in waypoint_targets():
        x_axis = np.array([math.cos(yaw), math.sin(yaw), 0.0])

        def residual(q, p=p, x_axis=x_axis):
            X = fk.poses(q[None])[0]
            return np.concatenate([X[:3, 3] - p, 0.3 * (X[:3, 2] - down),
                                   0.3 * (X[:3, 0] - x_axis), 0.03 * (q - NEUTRAL_POSTURE)])

        sol = least_squares(residual, np.clip(NEUTRAL_POSTURE, lo, hi), bounds=(lo, hi))
        out.append(sol.x)
    return np.array(out)


class PickPlacePath:
    """The desired joint path q_des(t) (Assumption 1), a Drake BsplineTrajectory.

    Args:
        waypoints: (k, n) joint waypoints (default :data:`WAYPOINTS`, Baxter's).
        duration: length of the motion, s.
        waypoint_times: when the path passes them (default :data:`WAYPOINT_TIMES`
            scaled to ``duration``; evenly spaced for other waypoints).
    """

    def __init__(self, waypoints=None, duration: float = DURATION, waypoint_times=None):
        self.duration = positive_float("duration", duration)
        if waypoints is None:
            waypoints = WAYPOINTS
            if waypoint_times is None:
                waypoint_times = np.asarray(WAYPOINT_TIMES) * (self.duration / DURATION)
        W = np.asarray(waypoints, dtype=float)
        if W.ndim != 2 or W.shape[0] < 2 or W.shape[1] < 1 or not np.all(np.isfinite(W)):
            raise ArmlabInputError(f"waypoints must be a finite (k, n) array with k >= 2, "
                                   f"got shape {W.shape}")
        k, n = W.shape
        times = (np.linspace(0.0, self.duration, k) if waypoint_times is None
                 else np.asarray(waypoint_times, float))
        if times.shape != (k,) or times[0] != 0.0 or abs(times[-1] - self.duration) > 1e-12 \
                or np.any(np.diff(times) <= 0):
            raise ArmlabInputError("waypoint times must rise from 0 to the duration, one per "
                                   "waypoint")
        order = 6
        basis = BsplineBasis(order, k + 4, KnotVectorType.kClampedUniform, 0.0, self.duration)
        # Ends tripled (rest, zero acceleration); the k - 2 interior control points are
        # solved so that the curve passes through the interior waypoints at their times.
        control = np.vstack([W[:1], W[:1], W[:1], np.zeros((k - 2, n)), W[-1:], W[-1:],
                             W[-1:]])
        if k > 2:
            N = np.array([[basis.EvaluateBasisFunctionI(j, float(t)) for j in range(k + 4)]
                          for t in times[1:-1]])
            fixed = np.r_[0, 1, 2, k + 1, k + 2, k + 3]
            free = np.arange(3, k + 1)
            rhs = W[1:-1] - N[:, fixed] @ control[fixed]
            control[free] = np.linalg.solve(N[:, free], rhs)
        self.waypoints = W.copy()
        self.waypoint_times = times
        self.trajectory = BsplineTrajectory(basis, [c.reshape(n, 1) for c in control])
        self._d1 = self.trajectory.MakeDerivative(1)
        self._d2 = self.trajectory.MakeDerivative(2)
        self.start = W[0].copy()
        self.end = W[-1].copy()
        self._zero = np.zeros(n)

    def q(self, t: float) -> np.ndarray:
        t = min(max(t, 0.0), self.duration)
        return self.trajectory.value(t)[:, 0]

    def sample(self, t: float) -> DesiredSample:
        """(q_des, qd_des, qdd_des) at ``t``, holding the end poses outside [0, T]."""
        if t <= 0.0:
            return DesiredSample(self.start.copy(), self._zero.copy(), self._zero.copy())
        if t >= self.duration:
            return DesiredSample(self.end.copy(), self._zero.copy(), self._zero.copy())
        return DesiredSample(self.trajectory.value(t)[:, 0], self._d1.value(t)[:, 0],
                             self._d2.value(t)[:, 0])

    def sample_many(self, times) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(N, n) arrays of q_des, qd_des, qdd_des at ``times``."""
        s = [self.sample(float(t)) for t in np.asarray(times, float)]
        return (np.array([x.q for x in s]), np.array([x.v for x in s]),
                np.array([x.a for x in s]))

    def bounds(self, samples: int = 6001) -> dict:
        """Largest |q_des - limits|, |qd_des|, |qdd_des| over a dense grid."""
        t = np.linspace(0.0, self.duration, samples)
        q, v, a = self.sample_many(t)
        return {"max_abs_velocity_rad_s": np.abs(v).max(axis=0),
                "max_abs_acceleration_rad_s2": np.abs(a).max(axis=0),
                "min_q_rad": q.min(axis=0), "max_q_rad": q.max(axis=0)}


def _box_distance(points: np.ndarray) -> np.ndarray:
    """Euclidean distance from points (N, 3) to the obstacle box (0 inside)."""
    d = np.maximum(np.maximum(OBSTACLE_MIN - points, points - OBSTACLE_MAX), 0.0)
    return np.linalg.norm(d, axis=1)


def obstacle_clearance(Q, arm: str = "right", per_segment: int = 8) -> np.ndarray:
    """Clearance (m) between the arm's links and the block for configurations Q (N, 7).

    Each link is the segment between successive frames of :data:`CHAIN_FRAMES`, taken
    as a capsule of radius :data:`LINK_RADIUS`; the clearance is the smallest distance
    from ``per_segment`` points on every segment to the box, minus the radius.
    """

    Q = np.atleast_2d(np.asarray(Q, float))
    frames = [ArmChainFK(arm, f).positions(Q) for f in CHAIN_FRAMES]
    s = np.linspace(0.0, 1.0, per_segment)
    best = np.full(Q.shape[0], math.inf)
    for a, b in zip(frames, frames[1:]):
        for u in s:
            best = np.minimum(best, _box_distance((1 - u) * a + u * b))
    return best - LINK_RADIUS


GENERIC_TRAVEL = 0.15
GENERIC_MAX_TRAVEL_RAD = 0.5
#: The share of each joint's effort limit the generic path's own inverse dynamics may
#: take. MultibodyPlant clamps actuation at the URDF's effort limits (a continuous
#: plant too), so a path that needs more cannot be tracked by any controller; the rest
#: is the feedback's headroom: the catch-up after a delayed start, a wrong model, a
#: payload.
GENERIC_EFFORT_SHARE = 0.5
#: Samples of the path on which its torque is checked.
GENERIC_TORQUE_SAMPLES = 121


def _effort_use(dyn, path) -> float:
    """max over the path and the joints of |tau_id_i| / effort_i (joints with a finite,
    positive effort limit only; 0 when none has one)."""
    effort = np.asarray(dyn.effort_limits, float)
    use = np.isfinite(effort) & (effort > 0)
    if not use.any():
        return 0.0
    t = np.linspace(0.0, path.duration, GENERIC_TORQUE_SAMPLES)
    Q, V, A = path.sample_many(t)
    tau = np.array([dyn.inverse_dynamics(q, v, a) for q, v, a in zip(Q, V, A)])
    return float((np.abs(tau[:, use]) / effort[use]).max())


def _low_gravity_centre(dyn, centre, lo, hi, d):
    """The centre, moved inside [lo + d, hi - d] to where holding the arm takes the
    smallest share of any joint's effort limit (bounded quasi-Newton from the range's
    centre; deterministic)."""
    from scipy.optimize import minimize

    effort = np.asarray(dyn.effort_limits, float)
    use = np.isfinite(effort) & (effort > 0)
    lower, upper = lo + d, hi - d

    def share(q):
        return float(np.sum((dyn.gravity(q)[use] / effort[use]) ** 2))

    res = minimize(share, np.clip(centre, lower, upper), method="L-BFGS-B",
                   bounds=list(zip(lower, upper)))
    return res.x if res.fun < share(centre) else centre


def joint_space_path(dyn, duration: float = DURATION) -> PickPlacePath:
    """The desired path of an arm with no task of its own (any serial arm).

    A documented, generic choice (the seed's task is Baxter's): every joint moves at
    once, inside its limits, from q_a = c - d to q_b = c + d and back, c the centre of
    its range (0 for an unbounded joint) and d = min(GENERIC_TRAVEL x range,
    GENERIC_MAX_TRAVEL_RAD); the same clamped quintic B-spline as the pick-and-place
    path (rest and zero acceleration at the ends), through (q_a, q_b, q_a) at
    (0, T/2, T). It exercises gravity, coupling and both directions of every joint.

    Within the arm's effort limits. Where that path's inverse dynamics take more than
    :data:`GENERIC_EFFORT_SHARE` of a joint's effort limit (the plant clamps at the
    limit), c moves to the pose inside the range where holding the arm takes the
    least of its limits, and the travel d shrinks (bisection on a common factor) until
    the path's torques fit; an arm that fits keeps the path above unchanged.
    """
    lo, hi = dyn.sampling_bounds()
    centre = np.where(np.isfinite(dyn.lower) & np.isfinite(dyn.upper), 0.5 * (lo + hi), 0.0)
    d = np.minimum(GENERIC_TRAVEL * (hi - lo), GENERIC_MAX_TRAVEL_RAD)

    def path_of(c, f):
        return PickPlacePath(np.array([c - f * d, c + f * d, c - f * d]), duration=duration)

    path = path_of(centre, 1.0)
    if _effort_use(dyn, path) <= GENERIC_EFFORT_SHARE:
        return path
    centre = _low_gravity_centre(dyn, centre, lo, hi, d)
    if _effort_use(dyn, path_of(centre, 1.0)) <= GENERIC_EFFORT_SHARE:
        return path_of(centre, 1.0)
    low, high = 0.0, 1.0
    for _ in range(12):  # the travel to 1/4096 of d
        mid = 0.5 * (low + high)
        low, high = (mid, high) if _effort_use(dyn, path_of(centre, mid)) \
            <= GENERIC_EFFORT_SHARE else (low, mid)
    return path_of(centre, max(low, 1.0 / 4096))


class HeldPath:
    """A path that holds its start pose for ``hold`` s, then runs ``motion``.

    A remote operator does not start a motion before the first command can reach the
    arm: with an input delay D^ nothing sent at t = 0 acts before t = D^, so a path
    that moves from t = 0 builds an error no controller can prevent (0.12-0.27 rad on
    the arm gallery at D = 1 s). Holding the start pose until ``hold`` >= D^ removes
    that causal transient; the motion itself is unchanged, shifted by ``hold``
    (``sample(t) = motion.sample(t - hold)``, at rest before ``hold`` and after
    ``hold + motion.duration``).

    Attributes:
        motion: the path that moves (``q``, ``sample``, ``start``, ``end``,
            ``duration``).
        hold: the start hold, s (>= 0).
        duration: ``hold + motion.duration``, s: when the motion ends.
    """

    def __init__(self, motion, hold: float):
        if isinstance(hold, bool) or not isinstance(hold, (int, float)) \
                or not math.isfinite(hold) or hold < 0:
            raise ArmlabInputError(f"--start-hold must be a finite time >= 0 s, got {hold!r}")
        self.motion = motion
        self.hold = float(hold)
        self.duration = self.hold + float(motion.duration)
        self.start = np.array(motion.start, float)
        self.end = np.array(getattr(motion, "end", motion.q(motion.duration)), float)

    def q(self, t: float) -> np.ndarray:
        return self.motion.q(float(t) - self.hold)

    def sample(self, t: float) -> DesiredSample:
        return self.motion.sample(float(t) - self.hold)

    def sample_many(self, times) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(N, n) arrays of q_des, qd_des, qdd_des at ``times``."""
        return self.motion.sample_many(np.asarray(times, float) - self.hold)


def start_hold_of(path) -> float:
    """The start hold of ``path``, s (0 for a path without one)."""
    return float(getattr(path, "hold", 0.0))


def motion_of(path):
    """The moving part of ``path`` (itself for a path without a start hold)."""
    return getattr(path, "motion", path)


def is_seed_path(dyn) -> bool:
    """Whether :func:`default_path` gives ``dyn`` the seed's pick-and-place path
    (Baxter's right arm) rather than the generic joint-space path."""
    return dyn.chain.preset == "right"


def default_path(dyn, duration: float = DURATION) -> PickPlacePath:
    """The pick-and-place path on Baxter's right arm, :func:`joint_space_path` on any
    other arm (the stored waypoints are the right arm's inverse kinematics)."""
    if is_seed_path(dyn) and duration == DURATION:
        return PickPlacePath()
    if is_seed_path(dyn):
        return PickPlacePath(duration=duration)
    return joint_space_path(dyn, duration)
