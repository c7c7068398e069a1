"""A more realistic robot than (2.5): friction, torque limits and encoders.

Each effect is a LeafSystem wired around the MultibodyPlant, unknown to every
controller model, and off by default so that the seed's experiments stay as they are.

* :class:`JointFriction`: viscous b v plus a smooth Coulomb c tanh(v / v_eps) on every
  joint, into the plant's ``applied_generalized_force``. The tanh keeps the right-hand
  side smooth, so the error-controlled integrator steps through velocity reversals
  instead of chattering on a sign switch; v_eps (default 0.01 rad/s, 1/50 of the
  path's peak joint speed) is the width of the smoothed stick region.
* :class:`TorqueSaturation`: the actuator torque clamped at the URDF's effort limits
  (Baxter: 50, 100, 50, 50, 15, 15, 15 N m) before it reaches the plant.
* :class:`EncoderSensor`: the measured [q; qd] the remote controller gets: angles
  quantized to the encoder resolution plus the seeded Gaussian noise of
  :class:`armlab.diagrams.delay.JointMeasurementNoise` (the same draws for the same
  seed), velocities carrying the difference of two readings' errors over Ts (Baxter
  differentiates its angle readings). With resolution 0 its output equals
  JointMeasurementNoise's.

Stiffness note: with viscous friction b the wrist roll W2 (inertia about its axis
~3e-4 kg m^2 along the path) has a time constant I / b of 0.6 ms at b = 0.5 N m s/rad,
and the smoothed Coulomb term adds a slope c / v_eps near v = 0. That is the physics
of the light wrist; the continuous integrator resolves it with smaller steps, which
is what makes friction cost wall time (see
:func:`armlab.simulation.delay.default_integrator`).
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from armlab.errors import ArmlabInputError
from armlab.validation import nonnegative_float

#: Width of the smoothed Coulomb stick region, rad/s.
DEFAULT_COULOMB_VELOCITY = 0.01


def _per_joint(name: str, value, n: int) -> np.ndarray:
    if np.ndim(value) == 0:
        return np.full(n, nonnegative_float(name, value))
    arr = np.asarray(value, dtype=float)
    if arr.shape != (n,):
        raise ArmlabInputError(f"{name} must be one number or {n}, got {value!r}")
    for v in arr:
        nonnegative_float(name, float(v))
    return arr


class JointFriction(LeafSystem):
    """tau_f = -(b v + c tanh(v / v_eps)) on each joint (a generalized force).

    Ports:
        state (input, 2n): the plant's [q; v].
        generalized_force (output, n): the friction torque (opposes v).

    Args:
        n: number of joints.
        viscous: b, N m s/rad (one value or n).
        coulomb: c, N m (one value or n).
        velocity_scale: v_eps, rad/s (> 0).
    """

    def __init__(self, n: int, viscous, coulomb, velocity_scale: float = DEFAULT_COULOMB_VELOCITY):
        super().__init__()
        self._n = int(n)
        self._b = _per_joint("viscous friction", viscous, self._n)
        self._c = _per_joint("Coulomb friction", coulomb, self._n)
        eps = nonnegative_float("Coulomb velocity scale", velocity_scale)
        if eps == 0:
            raise ArmlabInputError("Coulomb velocity scale must be > 0 rad/s (smooth model)")
        self._inv_eps = 1.0 / eps
        self.DeclareVectorInputPort("state", 2 * self._n)
        self.DeclareVectorOutputPort("generalized_force", BasicVector(self._n), self._calc,
                                     prerequisites_of_calc={self.all_input_ports_ticket()})

    def torque(self, v) -> np.ndarray:
        """The friction torque at joint velocities v."""
        v = np.asarray(v, float)
        return -(self._b * v + self._c * np.tanh(v * self._inv_eps))

    def _calc(self, context, output):
        x = self.get_input_port(0).Eval(context)
        output.SetFromVector(self.torque(x[self._n:]))


class TorqueSaturation(LeafSystem):
    """Clamp each joint's torque to [-limit, limit] (the actuators' effort limits).

    Ports:
        torque (input, n), saturated_torque (output, n).
    """

    def __init__(self, limits):
        super().__init__()
        lim = np.asarray(limits, dtype=float)
        if lim.ndim != 1 or not np.all(np.isfinite(lim)) or np.any(lim <= 0):
            raise ArmlabInputError(f"torque limits must be positive and finite, got {limits!r}")
        self._lim = lim
        n = lim.size
        self.DeclareVectorInputPort("torque", n)
        self.DeclareVectorOutputPort("saturated_torque", BasicVector(n), self._calc,
                                     prerequisites_of_calc={self.all_input_ports_ticket()})

    @property
    def limits(self) -> np.ndarray:
        return self._lim.copy()

    def _calc(self, context, output):
        u = self.get_input_port(0).Eval(context)
        output.SetFromVector(np.clip(u, -self._lim, self._lim))


class EncoderSensor(LeafSystem):
    """What the joint encoders report every Ts: quantized, noisy angles; differenced rates.

    At t_k the reading is y_k = Q(q(t_k)) + n_k, with Q rounding to a multiple of
    ``resolution`` (0: no quantization) and n_k the seeded draw of
    :meth:`JointMeasurementNoise.angle_noise` (std ``sigma``). Writing r_k = y_k - q(t_k)
    for the reading error, the reported velocity is qd(t_k) + (r_k - r_{k-1}) / Ts, the
    error a difference of two readings carries; r_{k-1} is kept in the discrete state
    (updated every Ts after the controller has read the output at t_k).

    Ports:
        state (input, 2n): the plant's true [q; qd].
        measured_state (output, 2n).
    """

    def __init__(self, n: int, period: float, resolution: float = 0.0, sigma: float = 0.0,
                 seed: int = 0):
        super().__init__()
        self._n = int(n)
        self._period = float(period)
        self._res = nonnegative_float("encoder resolution", resolution)
        self._sigma = nonnegative_float("noise", sigma)
        self._seed = int(seed)
        self._input = self.DeclareVectorInputPort("state", 2 * self._n)
        self._prev = self.DeclareDiscreteState(BasicVector(np.zeros(self._n)))
        self.DeclareVectorOutputPort("measured_state", BasicVector(2 * self._n), self._calc)
        self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._update)

    def angle_noise(self, k: int) -> np.ndarray:
        if k < 0 or self._sigma == 0.0:
            return np.zeros(self._n)
        return self._sigma * np.random.default_rng([self._seed, k]).standard_normal(self._n)

    def quantize(self, q) -> np.ndarray:
        q = np.asarray(q, float)
        return q if self._res == 0.0 else self._res * np.round(q / self._res)

    def reading_error(self, q, t: float) -> np.ndarray:
        k = int(math.floor(t / self._period + 1e-9))
        return self.quantize(q) - q + self.angle_noise(k)

    def initial_reading_error(self, q0) -> np.ndarray:
        """r_{-1}: the arm at rest at q0 before t = 0, read without noise."""
        return self.quantize(q0) - np.asarray(q0, float)

    def _calc(self, context, output):
        x = self._input.Eval(context)
        n = self._n
        r = self.reading_error(x[:n], context.get_time())
        prev = context.get_discrete_state(self._prev).get_value()
        output.SetFromVector(np.concatenate([x[:n] + r, x[n:] + (r - prev) / self._period]))

    def _update(self, context, discrete_state):
        x = self._input.Eval(context)
        discrete_state.get_mutable_vector(self._prev).SetFromVector(
            self.reading_error(x[:self._n], context.get_time()))


class TorqueReport(LeafSystem):
    """The robot's report of the torque that acted: its mean over each control period.

    Joint drives measure their torque; the firmware integrates it (here: exactly, a
    continuous state z' = tau) and reports, with each state sample, the mean over the
    period that ends there. An identifier on the remote side pairs that report with the
    state increment of the same period: exact for a held torque (the seed design, where
    the actuator torque is the delayed command) and for one the robot's own loop varies
    continuously (local gravity compensation, damping, its observer).

    Timing: at t_k, before the periodic update of t_k (which stores z(t_k)), the output
    is (z(t_k) - z(t_{k-1})) / Ts, the mean over [t_{k-1}, t_k): what a system updating
    at t_k reads.

    Ports:
        actuator_torque (input, n): the torque the drives apply.
        mean_torque (output, n): the mean over the period ending now.
    """

    def __init__(self, n: int, period: float, initial_torque=None):
        super().__init__()
        self._n, self._period = n, float(period)
        u0 = np.zeros(n) if initial_torque is None else np.asarray(initial_torque, float)
        self._tau = self.DeclareVectorInputPort("actuator_torque", n)
        self._z = self.DeclareContinuousState(n)
        # [z at the last period start; the mean reported before the first period ends]
        self._last = self.DeclareDiscreteState(BasicVector(np.zeros(n)))
        self._u0 = u0
        self.DeclareVectorOutputPort("mean_torque", BasicVector(n), self._calc,
                                     prerequisites_of_calc={self.xc_ticket(),
                                                            self.xd_ticket(),
                                                            self.time_ticket()})
        self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._update)

    def DoCalcTimeDerivatives(self, context, derivatives):
        derivatives.get_mutable_vector().SetFromVector(self._tau.Eval(context))

    def _calc(self, context, output):
        z = context.get_continuous_state_vector().CopyToVector()
        z_last = context.get_discrete_state(self._last).value()
        if context.get_time() < 0.5 * self._period:  # no period has ended yet
            output.SetFromVector(self._u0)
            return
        output.SetFromVector((z - z_last) / self._period)

    def _update(self, context, discrete_state):
        discrete_state.get_mutable_vector(self._last).SetFromVector(
            context.get_continuous_state_vector().CopyToVector())
