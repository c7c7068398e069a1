"""Executed-motion energy: B -> the S-curve run on the robot -> the energy it measured.

The map the robot gives extremum seeking (issue 13): for a rate vector B, the S-curve
(2.9) is executed on the realistic plant (:class:`~armlab.models.realistic_plant.PlantConfig`:
URDF joint damping, viscous + smooth Coulomb friction, torque saturation, payload,
velocity noise) under the tracking law of :mod:`armlab.controllers.computed_torque`
(kappa (3.72) on the seed's model plus integral action, 1 kHz, poles at -a), and the
energy (2.13) is what the robot measures: sum_k |tau_k qd_meas(t_k)| T_c from the
applied (saturated) torque and the measured velocity, with the true tracking error
and whether a command reached an effort limit.

Two implementations of one motion:

* :class:`ExecutedMotion` (this module): the whole closed loop compiled
  (:func:`armlab.controllers.tracking_kernels.executed_motion_kernel`), the plant by
  the linearly implicit Euler step of :mod:`armlab.models.kernels.friction_plant`
  (stiff friction taken implicitly), ~25-45 ms per 8 s motion: the one ES, the GA and
  the studies call. ``energy``/``energy_batch`` make it a drop-in cost for
  :func:`armlab.optimization.ga.run_ga_core`; :class:`ExecutedEnergyBlock` is the
  Drake cost block that replaces the StaticMap of Fig. 2.7
  (:func:`armlab.diagrams.extremum_seeking.make_es_diagram`).
* :func:`armlab.diagrams.executed_motion_drake.make_executed_motion_diagram`: the
  MultibodyPlant with Drake's LeafSystems (JointFriction, TorqueSaturation, the S1
  spring, the payload body) and an error-controlled integrator, the reference the
  compiled path is held to (its accuracy study: ``tests/diagrams/test_executed_motion.py``,
  ``armlab bench executed-motion``).

Noise: the k-th period's velocity noise is drawn from ``default_rng([seed, key])``,
key a 63-bit hash of B's bytes, so a motion's measurement depends on the seed and B
only: the same B measures the same, in any process and any batch (the GA's workers
stay deterministic), while every distinct probe of ES gets fresh noise.
"""

from __future__ import annotations

import hashlib
import multiprocessing as mp
import time
from dataclasses import dataclass, field

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from armlab.controllers.computed_torque import (
    DEFAULT_PERIOD,
    DEFAULT_RATE,
    ComputedTorqueLaw,
    TrackingGains3,
)
from armlab.controllers.tracking_kernels import executed_motion_kernel
from armlab.errors import ArmlabInputError
from armlab.models.dynamics import ArmDynamics
from armlab.models.kernels.chain import ChainConstants
from armlab.models.kernels.spring import spring_site
from armlab.models.options import ModelOptions
from armlab.models.realistic_plant import PlantConfig, PlantModel
from armlab.optimization.trajectory import (
    B_SCALE,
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
    integral action (False: kappa (3.72) itself, alpha = beta = a)."""

    rate: float = DEFAULT_RATE
    period: float = DEFAULT_PERIOD
    substeps: int = 1
    integral: bool = True

    def __post_init__(self):
        TrackingGains3.of_rate(self.rate)
        positive_float("servo period", self.period)
        positive_int("plant substeps", self.substeps)

    def gains(self, n: int = 7) -> TrackingGains3:
        return TrackingGains3.of_rate(self.rate, self.integral, n)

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


def noise_key(B, repeat: int = 0) -> int:
    """A 63-bit key of B's bytes and the repeat index (the noise stream of that run)."""
    digest = hashlib.blake2b(np.ascontiguousarray(B, dtype=float).tobytes()
                             + int(repeat).to_bytes(8, "little"), digest_size=8)
    return int.from_bytes(digest.digest(), "little") >> 1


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
        self.plant = PlantModel(arm, options, plant)
        n = self.n = self.model.n
        self._ctrl_chain = ChainConstants.from_model(self.model.model,
                                                     "the tracking law").packed
        self._ctrl_spring, self._ctrl_site = spring_site(self.model)
        self.gains = tracking.gains(n)
        self.law = ComputedTorqueLaw(self.model, self.gains)
        q0 = self.trajectory.D
        self.holding_torque = self.plant.holding_torque(q0)
        self.z0 = self.law.holding_integral(q0, self.holding_torque)
        self.limits = self.plant.effort_limits
        self.evaluations = 0

    def velocity_noise(self, B, repeat: int = 0) -> np.ndarray:
        """The (K, n) velocity noise of run ``repeat`` of the motion of B ((0, n) when
        noise is off)."""
        sigma = self.plant_config.noise
        if sigma == 0.0:
            return np.empty((0, self.n))
        rng = np.random.default_rng([self.plant_config.seed, noise_key(B, repeat)])
        return sigma * rng.standard_normal((self.K, self.n))

    def run(self, B, record: bool = False, bounded: bool = True,
            repeat: int = 0) -> ExecutedResult:
        """Execute the motion of B (within (2.15)-(2.16) if ``bounded``); ``repeat``
        numbers the runs of one B (each has its own noise)."""
        B = check_B(B, bounded=bounded)
        start = time.perf_counter()
        n, K, tr = self.n, self.K, self.trajectory
        energy, true, err, info = np.empty(n), np.empty(n), np.empty(n), np.empty(4)
        shape = (K, n) if record else (0, n)
        logs = [np.zeros(shape) for _ in range(3)]
        p = self.plant
        executed_motion_kernel(
            self._ctrl_chain, self._ctrl_spring, self._ctrl_site, p.chain, p.extra,
            tr.A, B, tr.C, tr.D, self.gains.kp, self.gains.kd, self.gains.ki, self.z0,
            self.limits, bool(self.plant_config.saturate), True, self.tracking.period,
            self.tracking.substeps, K, self.velocity_noise(B, repeat), SPEED_BOUND, record,
            energy, true, err, info, *logs)
        self.evaluations += 1
        ok = info[0] == 0
        done = int(info[1])
        out = {}
        if record:
            T = self.tracking.period
            out = {"t": np.arange(done) * T, "q": logs[0][:done], "qd_measured": logs[1][:done],
                   "tau": logs[2][:done]}
        return ExecutedResult(
            float(energy.sum()) if ok else float("inf"), energy.copy(),
            float(true.sum()) if ok else float("inf"),
            float(err.max()) if ok else float("inf"), err.copy(), bool(info[2] > 0),
            float(info[2]) / max(done, 1), "ok" if ok else "diverged",
            done * self.tracking.period, float(info[3]), time.perf_counter() - start, out)

    def energy(self, B, bounded: bool = True) -> float:
        """The measured energy of the motion of B, J (inf if the motion diverged)."""
        return self.run(B, bounded=bounded).energy_J

    def energy_batch(self, B, bounded: bool = True) -> np.ndarray:
        """Energies of many motions (rows of B); each row as :meth:`energy` alone."""
        B = np.atleast_2d(np.asarray(B, dtype=float))
        return np.array([self.energy(b, bounded=bounded) for b in B])

    def describe(self) -> dict:
        return {"arm": self.arm, "plant": self.plant.describe(),
                "tracking": {**self.tracking.describe(), **self.gains.describe()},
                "duration_s": self.duration, "servo_periods": self.K,
                "energy_sum": "sum_k |tau_k qd_meas(t_k)| T_c (2.13) at the servo rate"}


_POOL_MOTION = None


def _pool_energy(rows):
    return _POOL_MOTION.energy_batch(rows)


def energy_batch_parallel(motion: ExecutedMotion, B, workers: int = 1) -> np.ndarray:
    """:meth:`ExecutedMotion.energy_batch` over ``workers`` forked processes (the same
    numbers: each motion depends on its B alone)."""
    global _POOL_MOTION
    B = np.atleast_2d(np.asarray(B, dtype=float))
    if workers <= 1 or B.shape[0] < 2:
        return motion.energy_batch(B)
    _POOL_MOTION = motion
    with mp.get_context("fork").Pool(workers) as pool:
        parts = pool.map(_pool_energy, np.array_split(B, workers))
    motion.evaluations += B.shape[0]
    return np.concatenate(parts)


class ExecutedEnergyBlock(LeafSystem):
    """The cost block of Fig. 2.7 on the robot: one executed motion per ES iteration.

    Ports:
        B (input, 7): the probe, in the ES's units (B_n = B x 10^4 by default).
        cost (output, 1): the energy the plant measured, J.
        tracking_error (output, 1): max |q_des - q| of that motion, rad.
        saturated (output, 1): 1 if a command reached an effort limit, else 0.

    The outputs of one probe come from one motion (cached per input value).

    Args:
        motion: :class:`ExecutedMotion`.
        scale: B = input / scale (default :data:`B_SCALE`, the normalization (2.25)).
    """

    def __init__(self, motion: ExecutedMotion, scale: float = B_SCALE):
        super().__init__()
        self.motion = motion
        self._scale = float(scale)
        self.evaluations = 0
        self.history: list[dict] = []
        self._last = None
        self.DeclareVectorInputPort("B", motion.n)
        self.DeclareVectorOutputPort("cost", BasicVector(1), self._calc_cost,
                                     prerequisites_of_calc={self.all_input_ports_ticket()})
        self.DeclareVectorOutputPort("tracking_error", BasicVector(1), self._calc_err,
                                     prerequisites_of_calc={self.all_input_ports_ticket()})
        self.DeclareVectorOutputPort("saturated", BasicVector(1), self._calc_sat,
                                     prerequisites_of_calc={self.all_input_ports_ticket()})

    def result(self, context) -> ExecutedResult:
        """The motion of the probe at the input (run once per distinct probe)."""
        Bn = np.array(self.get_input_port(0).Eval(context), dtype=float)
        if self._last is None or not np.array_equal(self._last[0], Bn):
            r = self.motion.run(Bn / self._scale)
            self.evaluations += 1
            self.history.append({"B": (Bn / self._scale).tolist(), "energy_J": r.energy_J,
                                 "tracking_max_abs_error_rad": r.tracking_max_abs_error_rad,
                                 "saturated": r.saturated})
            self._last = (Bn, r)
        return self._last[1]

    def _calc_cost(self, context, output):
        output.SetFromVector([self.result(context).energy_J])

    def _calc_err(self, context, output):
        output.SetFromVector([self.result(context).tracking_max_abs_error_rad])

    def _calc_sat(self, context, output):
        output.SetFromVector([float(self.result(context).saturated)])
