"""Executed-motion energy: B -> the S-curve run on the robot -> the energy it measured.

The map the robot gives extremum seeking: for a rate vector B, the S-curve
(2.9) is executed on the realistic plant (:class:`~armlab.models.realistic_plant.PlantConfig`:
URDF joint damping, viscous + smooth Coulomb friction, torque saturation, payload,
velocity noise) under the tracking law of :mod:`armlab.controllers.computed_torque`
(kappa (3.72) on the seed's model plus integral action, 1 kHz, poles at -a), and the
energy (2.13) is what the robot measures: sum_k |tau_k qd_meas(t_k)| T_c from the
applied (saturated) torque and the measured velocity, with the true tracking error
and whether a command reached an effort limit.

The meter under velocity noise (:func:`offline_velocity`): |tau (v + n)| rectifies
the noise (E|tau (v + n)| >= |tau v|), a bias of the meter that depends on B and
is not energy the actuators delivered. The robot logs the whole motion, so the
measured energy is computed after it from the logged velocity smoothed by a
centred (zero-phase) moving average over 1/a (:data:`METER_WINDOW_RATES`): the
closed loop's poles are at -a, so velocity content faster than a is sensor noise,
not motion; the average cuts the noise's variance by the window length (13 samples
at 1 kHz, a = 80 1/s) and changes a sinusoid at a by 4 %, the motion's own
(seconds-long) velocity by far less. The derivative action on the noisy velocity
is real (it changes the torques, and the energy the actuators deliver, as on a
robot) and stays. Noise-free, the meter is the servo-rate sum itself (no filter:
nothing to remove).

The law under velocity noise reads the measured velocity through the drive's
low-pass filter (:mod:`armlab.controllers.velocity_filter`: first order, the lowest
cutoff that leaves the sampled loop 45 deg of phase margin, 490 rad/s at a = 80 1/s
and 1 kHz; ``TrackingConfig.filter_order``): the derivative action turns velocity
noise into torque chatter, and the filter passes 0.49 of the noise's deviation.
Noise-free there is no filter (nothing to remove; the margin kept whole), bit for
bit the loop without one. The meter reads the sensor itself, as it is logged.

Two implementations of one motion:

* :class:`ExecutedMotion` (this module): the whole closed loop compiled
  (:func:`armlab.controllers.tracking_kernels.executed_motion_kernel`), the plant by
  the linearly implicit Euler step of :mod:`armlab.models.kernels.friction_plant`
  (stiff friction taken implicitly), ~25-45 ms per 8 s motion: the one ES, the GA and
  the studies call. ``energy``/``energy_batch`` make it a drop-in cost for
  :func:`armlab.optimization.ga.run_ga_core`;
  :class:`~armlab.diagrams.executed_cost.ExecutedEnergyBlock` is the Drake cost block
  that replaces the StaticMap of Fig. 2.7
  (:func:`armlab.diagrams.extremum_seeking.make_es_diagram`), and
  :func:`~armlab.diagrams.executed_cost.energy_batch_parallel` runs a batch over
  worker processes.
* :func:`armlab.diagrams.executed_motion_drake.make_executed_motion_diagram`: the
  MultibodyPlant with Drake's LeafSystems (JointFriction, TorqueSaturation, the S1
  spring, the payload body) and an error-controlled integrator, the reference the
  compiled path is held to (its accuracy study: ``tests/diagrams/test_executed_motion.py``,
  ``armlab bench executed-motion``).

Noise: the k-th period's velocity noise of a motion is drawn from
``default_rng([seed, stream, *index])``: the plant's seed, the stream of the
evaluation's role and its index in that stream's sequence (:func:`noise_key`):
``STREAM_RUN`` (a motion run on its own: the records, the replays; index the repeat,
default 0), ``STREAM_REPEAT`` (the repeats of the nominal motion that measure the
cost's noise), ``STREAM_DESIGN`` (ES's design probes, in the order they are run),
``STREAM_ES`` (ES iteration l: :class:`~armlab.diagrams.executed_cost.ExecutedEnergyBlock`
reads l from the seeker's ``iteration`` port) and ``STREAM_BATCH`` (a batch's rows, numbered by the
caller: the GA's running count of its evaluations, fixed by its own bookkeeping, so
its result does not depend on how the rows are split among workers). Nothing in
the key is a computed float: two machines whose B's differ in their last bits
(BLAS, SIMD) draw the same noise for the same evaluation, so the measurement of
evaluation k differs between them by the O(1 ulp) change of the motion, not by a
fresh draw. Every evaluation of a search gets its own draw, as on a robot.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from armlab.controllers.computed_torque import (
    DEFAULT_PERIOD,
    DEFAULT_RATE,
    ComputedTorqueLaw,
    TrackingGains3,
)
from armlab.controllers.tracking_kernels import executed_motion_kernel
from armlab.controllers.velocity_filter import VelocityFilter, drive_filter
from armlab.errors import ArmlabInputError
from armlab.models.dynamics import ArmDynamics
from armlab.models.kernels.chain import ChainConstants
from armlab.models.kernels.spring import spring_site
from armlab.models.options import ModelOptions
from armlab.models.realistic_plant import PlantConfig, PlantModel
from armlab.optimization.trajectory import (
    DEFAULT_DT,
    DEFAULT_N,
    SCurve,
    check_B,
    seed_trajectory,
)
from armlab.validation import positive_float, positive_int

#: |qd| beyond which a motion has diverged, rad/s (10x Baxter's fastest joint limit).
SPEED_BOUND = 40.0


@dataclass(frozen=True)
class TrackingConfig:
    """The tracking loop: pole rate a (1/s), servo period (s), plant steps per period,
    integral action (False: kappa (3.72) itself, alpha = beta = a), and the order of
    the drive's velocity filter on a noisy plant (:meth:`velocity_filter`; 0: none)."""

    rate: float = DEFAULT_RATE
    period: float = DEFAULT_PERIOD
    substeps: int = 1
    integral: bool = True
    filter_order: int = 1

    def __post_init__(self):
        TrackingGains3.of_rate(self.rate)
        positive_float("servo period", self.period)
        positive_int("plant substeps", self.substeps)
        if self.filter_order not in (0, 1, 2):
            raise ArmlabInputError(f"velocity filter order must be 0 (none), 1 or 2, "
                                   f"got {self.filter_order!r}")

    def gains(self, n: int = 7) -> TrackingGains3:
        return TrackingGains3.of_rate(self.rate, self.integral, n)

    def velocity_filter(self, noise: float) -> VelocityFilter | None:
        """The filter the law reads velocity through: with velocity noise, the lowest
        cutoff that leaves the sampled loop 45 deg of phase margin
        (:func:`~armlab.controllers.velocity_filter.drive_filter`); without noise none
        (module docstring: nothing to remove, and the margin kept whole); none either
        at ``filter_order`` 0 (the raw measurement, for comparison)."""
        if noise == 0.0 or self.filter_order == 0:
            return None
        g = self.gains(1)
        return drive_filter(g.kp[0], g.kd[0], g.ki[0], self.period, self.filter_order)

    def describe(self) -> dict:
        return {"law": "kappa (3.72) + integral" if self.integral else "kappa (3.72)",
                "rate_1_s": self.rate, "period_s": self.period,
                "plant_substeps": self.substeps}


@dataclass
class ExecutedResult:
    """One executed motion: energy measured on the plant and how well it tracked."""

    energy_J: float
    per_joint_J: np.ndarray
    true_energy_J: float
    tracking_max_abs_error_rad: float
    per_joint_max_error_rad: np.ndarray
    saturated: bool
    saturated_fraction: float
    status: str
    t_end_s: float
    peak_speed_rad_s: float
    wall_s: float
    logs: dict = field(default_factory=dict)

    def as_dict(self) -> dict:
        return {"plant_energy_J": self.energy_J, "per_joint_J": self.per_joint_J.tolist(),
                "plant_true_energy_J": self.true_energy_J,
                "tracking_max_abs_error_rad": self.tracking_max_abs_error_rad,
                "per_joint_max_error_rad": self.per_joint_max_error_rad.tolist(),
                "saturated": self.saturated, "saturated_fraction": self.saturated_fraction,
                "status": self.status, "t_end_s": self.t_end_s,
                "peak_speed_rad_s": self.peak_speed_rad_s, "wall_s": self.wall_s}


#: the offline meter's moving-average window, in closed-loop time constants 1/a
METER_WINDOW_RATES = 1.0


def offline_velocity(v, half: int) -> np.ndarray:
    """The logged velocity (K, n) under a centred moving average of 2 half + 1 samples
    (shortened at the ends: the mean of the samples there are); zero phase, so the
    smoothed velocity is not delayed against the logged torque."""
    v = np.asarray(v, dtype=float)
    K = v.shape[0]
    c = np.concatenate([np.zeros((1, v.shape[1])), np.cumsum(v, axis=0)])
    k = np.arange(K)
    lo, hi = np.maximum(k - half, 0), np.minimum(k + half + 1, K)
    return (c[hi] - c[lo]) / (hi - lo)[:, None]


#: noise streams (module docstring): what an evaluation is in its optimizer's sequence
STREAM_RUN, STREAM_REPEAT, STREAM_DESIGN, STREAM_ES, STREAM_BATCH = range(5)


def noise_key(stream: int, *index: int) -> tuple:
    """The noise key ``(stream, *index)`` of an evaluation: integers >= 0 only (no float
    enters a key, so the noise of evaluation k is the same on every machine)."""
    key = (stream, *index)
    for x in key:
        if isinstance(x, bool) or not isinstance(x, (int, np.integer)) or x < 0:
            raise ArmlabInputError(f"noise key {key!r}: every entry must be an integer >= 0")
    return tuple(int(x) for x in key)


class ExecutedMotion:
    """B -> one S-curve motion executed on the plant (compiled; module docstring).

    Args:
        plant: :class:`PlantConfig`.
        tracking: :class:`TrackingConfig`.
        arm: ``"right"`` or ``"left"``.
        options: the seed's model switches (the controller's model; the plant starts
            from the same links).
        trajectory: the S-curve family (default Tables 2.5-2.6).
        duration: s (default N dt = 8 s of (2.13)).
    """

    #: :meth:`energy_batch` takes the evaluation number of its first row (the GA's)
    keyed_batches = True

    def __init__(self, plant: PlantConfig | None = None, tracking: TrackingConfig | None = None,
                 arm: str = "right", options: ModelOptions | None = None,
                 trajectory: SCurve | None = None, duration: float = DEFAULT_N * DEFAULT_DT):
        self.plant_config = plant = plant or PlantConfig()
        self.tracking = tracking = tracking or TrackingConfig()
        self.options = options = (options or ModelOptions()).with_(damping=False)
        self.arm = arm
        self.trajectory = trajectory or seed_trajectory()
        self.duration = positive_float("duration", duration)
        self.K = int(round(self.duration / tracking.period))
        if abs(self.K * tracking.period - self.duration) > 1e-9 * self.duration:
            raise ArmlabInputError(f"duration {duration!r} s is not a whole number of servo "
                                   f"periods ({tracking.period!r} s)")
        self.model = ArmDynamics(arm, options)   # the controller's: the seed's (2.5)
        if plant is not None and plant.rotor_inertia != 0.0:
            raise ArmlabInputError("the executed-motion kernels do not model rotor inertia "
                                   "yet; it is a switch of the delayed loop's plant")
        self.plant = PlantModel(arm, options, plant)
        n = self.n = self.model.n
        self._ctrl_chain = ChainConstants.from_model(self.model.model,
                                                     "the tracking law").packed
        self._ctrl_spring, self._ctrl_site = spring_site(self.model)
        self.gains = tracking.gains(n)
        self.velocity_filter = tracking.velocity_filter(plant.noise)
        self.law = ComputedTorqueLaw(self.model, self.gains)
        q0 = self.trajectory.D
        self.holding_torque = self.plant.holding_torque(q0)
        self.z0 = self.law.holding_integral(q0, self.holding_torque)
        self.limits = self.plant.effort_limits
        self.evaluations = 0

    def velocity_noise(self, key: tuple | None = None) -> np.ndarray:
        """The (K, n) velocity noise of the evaluation ``key`` (:func:`noise_key`;
        default ``(STREAM_RUN, 0)``), (0, n) when noise is off."""
        sigma = self.plant_config.noise
        if sigma == 0.0:
            return np.empty((0, self.n))
        key = noise_key(STREAM_RUN, 0) if key is None else noise_key(*key)
        rng = np.random.default_rng([self.plant_config.seed, *key])
        return sigma * rng.standard_normal((self.K, self.n))

    def run(self, B, record: bool = False, bounded: bool = True,
            key: tuple | None = None) -> ExecutedResult:
        """Execute the motion of B (within (2.15)-(2.16) if ``bounded``); ``key``
        names the evaluation whose noise it measures (:meth:`velocity_noise`)."""
        B = check_B(B, bounded=bounded)
        noise = self.velocity_noise(key)
        start = time.perf_counter()
        n, K, tr = self.n, self.K, self.trajectory
        energy, true, err, info = np.empty(n), np.empty(n), np.empty(n), np.empty(4)
        noisy = noise.shape[0] > 0
        shape = (K, n) if (record or noisy) else (0, n)
        logs = [np.zeros(shape) for _ in range(4)]
        p = self.plant
        executed_motion_kernel(
            self._ctrl_chain, self._ctrl_spring, self._ctrl_site, p.chain, p.extra,
            tr.A, B, tr.C, tr.D, self.gains.kp, self.gains.kd, self.gains.ki, self.z0,
            self.limits, bool(self.plant_config.saturate), True, self.tracking.period,
            self.tracking.substeps, K, noise, *self._filter_args(), SPEED_BOUND,
            record or noisy, energy, true, err, info, *logs)
        self.evaluations += 1
        ok = info[0] == 0
        done = int(info[1])
        if noisy and ok:
            energy = self.offline_energy(logs[2][:done], logs[1][:done])
        out = {}
        if record:
            T = self.tracking.period
            out = {"t": np.arange(done) * T, "q": logs[0][:done], "qd_measured": logs[1][:done],
                   "tau": logs[2][:done], "qd_law": logs[3][:done]}
        return ExecutedResult(
            float(energy.sum()) if ok else float("inf"), energy.copy(),
            float(true.sum()) if ok else float("inf"),
            float(err.max()) if ok else float("inf"), err.copy(), bool(info[2] > 0),
            float(info[2]) / max(done, 1), "ok" if ok else "diverged",
            done * self.tracking.period, float(info[3]), time.perf_counter() - start, out)

    def _filter_args(self) -> tuple:
        f = self.velocity_filter
        return (0.0, 0) if f is None else (f.pole, f.order)

    def offline_energy(self, tau, v_measured) -> np.ndarray:
        """Per-joint measured energy (2.13) from the logged torque and measured velocity,
        the velocity smoothed by :func:`offline_velocity` over 1/a (module docstring), J."""
        T = self.tracking.period
        half = int(round(METER_WINDOW_RATES / (self.tracking.rate * T))) // 2
        return np.sum(np.abs(tau * offline_velocity(v_measured, half)), axis=0) * T

    def energy(self, B, bounded: bool = True, key: tuple | None = None) -> float:
        """The measured energy of the motion of B, J (inf if the motion diverged)."""
        return self.run(B, bounded=bounded, key=key).energy_J

    def energy_batch(self, B, bounded: bool = True, first: int | None = None) -> np.ndarray:
        """Energies of many motions (rows of B); each row as :meth:`energy` alone.
        ``first``: row i is evaluation ``first + i`` of ``STREAM_BATCH`` (None: every
        row a run of its own, ``STREAM_RUN`` 0)."""
        B = np.atleast_2d(np.asarray(B, dtype=float))
        keys = [None] * len(B) if first is None else \
            [(STREAM_BATCH, first + i) for i in range(len(B))]
        return np.array([self.energy(b, bounded=bounded, key=k) for b, k in zip(B, keys)])

    def describe(self) -> dict:
        return {"arm": self.arm, "plant": self.plant.describe(),
                "tracking": {**self.tracking.describe(), **self.gains.describe(),
                             **({} if self.velocity_filter is None else
                                {"velocity_filter": self.velocity_filter.describe()})},
                "duration_s": self.duration, "servo_periods": self.K,
                "energy_sum": "sum_k |tau_k qd_meas(t_k)| T_c (2.13) at the servo rate"
                if self.plant_config.noise == 0.0 else
                "sum_k |tau_k qd_f(t_k)| T_c (2.13), qd_f the logged velocity under a "
                "centred moving average over 1/a"}
