"""The robot side's own sensing, as joint firmware has it: encoders sampled at the
loop rate, quantized, with noise, and the velocity from filtered differencing.

Every tick T_r the encoder reads q + n (n white, std ``noise``, drawn from
(seed, tick) only) rounded to its resolution Delta,

    q_k = Delta round((q(t_k) + n_k) / Delta),

differences it, v_raw = (q_k - q_{k-1}) / T_r, and low-passes the difference,
v_k = lam v_{k-1} + (1 - lam) v_raw, lam = exp(-w_f T_r). The robot-side loop and its
observer read [q_k; v_k], held until the next tick (the firmware's zero-order hold),
never the plant's state.

The cutoff (:func:`velocity_cutoff`): w_f = 10 c, ten times the local loop's damping
rate c, so the filter's phase lag at the loop's own bandwidth is atan(0.1) = 5.7 deg
(what the damping loses), capped at a quarter of the sampling rate (pi / (2 T_r)), past
which the filter no longer filters. Differencing turns the quantization's uniform
error (std Delta / sqrt(12)) into sqrt(2) Delta / (sqrt(12) T_r): 0.16 rad/s for a
14-bit encoder (3.8e-4 rad) at 1 kHz; after the filter at w_f = 200 1/s, 0.021 rad/s
(:func:`velocity_noise`).
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from armlab.errors import ArmlabInputError
from armlab.models.kernels.encoder import encoder_filter_into, encoder_reading_into

#: A 14-bit absolute encoder on the joint: 2 pi / 2^14 rad (Baxter's, and the default
#: for an arm whose URDF does not say).
ENCODER_14_BIT = 2.0 * math.pi / 2**14


def velocity_cutoff(damping_rate: float, tick: float) -> float:
    """w_f = 10 c, capped at pi / (2 T_r) (module docstring), rad/s; c = 0 (no local
    damping): the cap."""
    cap = math.pi / (2.0 * tick)
    return min(10.0 * damping_rate, cap) if damping_rate > 0 else cap


#: The share of a joint's effort limit the momentum observer's noise std may take
#: (:func:`observer_gain_for_sensing`): its 4-sigma peaks within a tenth of the limit,
#: nine tenths left for the motion.
OBSERVER_NOISE_SHARE = 0.025


def velocity_noise(resolution: float, noise: float, tick: float, cutoff: float) -> float:
    """The std of the filtered velocity, rad/s, for a white reading error of variance
    sigma_q^2 = Delta^2 / 12 + noise^2 (quantization as uniform error): differencing
    then the filter is the impulse response (1 - lam) (1 - z^-1) / (1 - lam z^-1) / T_r,
    whose squares sum to (1 - lam)^2 2 / (1 + lam), so
    sigma_v = sigma_q (1 - lam) sqrt(2 / (1 + lam)) / T_r."""
    sigma_q = math.sqrt(resolution**2 / 12.0 + noise**2)
    lam = math.exp(-cutoff * tick)
    return sigma_q * (1.0 - lam) * math.sqrt(2.0 / (1.0 + lam)) / tick


def observer_gain_for_sensing(gain: float, inertia_rows, effort_limits,
                              sigma_v: float) -> np.ndarray:
    """K_I,i = min(K_I, s tau_max,i / (m_i sigma_v)) per joint, 1/s (a diagonal gain:
    each joint keeps the fastest observer its own noise allows).

    The momentum observer's residual passes the measured momentum's noise with gain
    K_I above its own bandwidth: on joint i, p_i = sum_j M_ij v_j carries
    m_i sigma_v with m_i = |M_i.| (the row's norm: independent noise on every joint),
    so r_noise ~ K_I m_i sigma_v. It is bounded to :data:`OBSERVER_NOISE_SHARE` of each
    joint's effort limit, so the observer does not spend the actuators on noise; a
    slower observer still removes the slow disturbances it is for (payload weight,
    the model's gravity error, friction).

    Friction asks the other way, K_I,i >= b_i / (rho m_i) for an apparent-inertia
    error b_i / (K_I m_i) within rho (:mod:`armlab.controllers.local_observer`). Both
    bounds scale as 1 / m_i, so they meet where b_i sigma_v <= rho s tau_max,i,
    whatever the inertia. ``gain``, the cap (the robust design's 200 1/s), equals the
    velocity filter's cutoff: the observer is no faster than the velocity it reads, and
    a higher cap gains nothing on the map. The K_I x noise map:
    docs/robot_conditions.md, "The gain, mapped"."""
    m = np.asarray(inertia_rows, dtype=float)
    tau = np.asarray(effort_limits, dtype=float)
    if sigma_v <= 0:
        return np.full(m.shape, float(gain))
    return np.minimum(float(gain), OBSERVER_NOISE_SHARE * tau / (m * sigma_v))


def reading_noise(seed: int, tick: int, n: int, noise: float) -> np.ndarray:
    """n_k, the encoders' reading noise at tick k (std ``noise`` rad): drawn from
    (seed, k) only, so any tick's noise is known without running the ticks before."""
    rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence([seed, int(tick)])))
    return noise * rng.standard_normal(n)


def noise_table(seed: int, first: int, count: int, n: int, noise: float) -> np.ndarray:
    """(count, n): :func:`reading_noise` of ticks ``first`` .. ``first + count - 1``
    (zeros without noise), what the compiled loop reads in place of the block's draws."""
    if noise <= 0:
        return np.zeros((count, n))
    return np.array([reading_noise(seed, first + k, n, noise) for k in range(count)])


class RobotEncoder(LeafSystem):
    """Input ``state`` (2n, the plant's [q; qd]), output ``sensed_state`` (2n, [q_k; v_k]):
    the module docstring's sampled, quantized, noisy encoder and filtered velocity.

    Args:
        n: joints.
        tick: T_r, s.
        resolution: Delta, rad (0: not quantized).
        noise: std of the reading noise, rad.
        cutoff: w_f of the velocity filter, rad/s.
        seed: the noise's seed.
        q0: the pose at rest before t = 0 (the first difference starts from it).
    """

    def __init__(self, n: int, tick: float, resolution: float, noise: float, cutoff: float,
                 seed: int, q0):
        super().__init__()
        if not (tick > 0 and resolution >= 0 and noise >= 0 and cutoff > 0):
            raise ArmlabInputError(f"robot encoder needs tick > 0, resolution >= 0, noise "
                                   f">= 0 and cutoff > 0, got {tick!r}, {resolution!r}, "
                                   f"{noise!r}, {cutoff!r}")
        self._n, self._T = int(n), float(tick)
        self._res, self._sigma, self._seed = float(resolution), float(noise), int(seed)
        self._lam = math.exp(-float(cutoff) * self._T)
        q0 = np.asarray(q0, dtype=float).reshape(self._n)
        # state: [q_k (n), v_k (n), tick counter (1)]
        self._x0 = np.concatenate([self._read(q0, None), np.zeros(self._n), [0.0]])
        self._xd = self.DeclareDiscreteState(2 * self._n + 1)
        self.DeclareVectorInputPort("state", 2 * self._n)
        self.DeclareVectorOutputPort("sensed_state", BasicVector(2 * self._n), self._out,
                                     prerequisites_of_calc={self.xd_ticket()})
        self.DeclarePeriodicDiscreteUpdateEvent(self._T, 0.0, self._update)

    def initial_state(self) -> np.ndarray:
        return self._x0.copy()

    def _read(self, q, k) -> np.ndarray:
        """q_k of the pose q at tick k (None: the reading at rest, without noise)."""
        noise = (reading_noise(self._seed, k, self._n, self._sigma)
                 if self._sigma > 0 and k is not None else np.zeros(self._n))
        out = np.empty(self._n)
        encoder_reading_into(np.ascontiguousarray(q, dtype=float), noise, self._res, out)
        return out

    def _update(self, context, discrete_state):
        x = context.get_discrete_state(self._xd).get_value()
        n = self._n
        k = int(round(x[-1]))
        reading = self._read(self.get_input_port(0).Eval(context)[:n], k)
        q, v = x[:n].copy(), x[n:2 * n].copy()
        encoder_filter_into(q, v, reading, self._lam, self._T)
        discrete_state.get_mutable_vector(self._xd).SetFromVector(
            np.concatenate([q, v, [k + 1]]))

    @property
    def constants(self) -> tuple:
        """(T_r, Delta, noise std, seed, lam = exp(-w_f T_r)): what a compiled loop
        reads the same encoders with (:mod:`armlab.models.kernels.encoder`)."""
        return self._T, self._res, self._sigma, self._seed, self._lam

    def _out(self, context, output):
        x = context.get_discrete_state(self._xd).get_value()
        output.SetFromVector(x[:2 * self._n])
