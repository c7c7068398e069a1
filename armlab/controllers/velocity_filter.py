"""The drive's velocity filter: what a noisy velocity sensor comes with, and its cutoff.

A joint drive does not feed its raw velocity estimate to the derivative action: it
reads it through a low-pass filter. Here the filter is ``order`` cascaded first-order
stages at the cutoff w_f (order 2: the critically damped second-order low-pass),
sampled at the servo period T by matched poles,

    y_k = lam y_{k-1} + (1 - lam) x_k,   lam = exp(-w_f T),

unit DC gain and no delay beyond its own (x_k is the sample taken at t_k).

The filter acts inside the tracking loop, so its phase lag costs phase margin. After
the computed-torque law of :mod:`armlab.controllers.computed_torque` the error of each
joint sees a double integrator, and the loop, broken at the acceleration command, is

    L(z) = K_d F(z) G_v(z) + (K_p + K_i T / (z - 1)) G_q(z),
    G_q(z) = T^2 (z + 1) / (2 (z - 1)^2),  G_v(z) = T / (z - 1)

(the zero-order hold exactly; :func:`loop_phase_margin`). At a = 80 1/s and 1 kHz the
unfiltered loop crosses over at 245 rad/s with a phase margin of 64.6 deg (71.2 deg
continuous; the hold's half-period delay takes the rest). The cutoff rule
(:func:`cutoff_for_phase_margin`): the lowest cutoff that keeps the phase margin at
:data:`PHASE_MARGIN_FLOOR_DEG` = 45 deg, the usual floor of a robust loop design (a
margin under 45 deg means a resonant closed loop, overshoot above ~20 %). Lower is
not bought: the margin falls fast (first order: 40.5 deg at 5a, 27.9 deg at 3a).
Higher would leave more noise for no need of the loop. At a = 80 1/s, 1 kHz, first
order this is w_f = 6.1 a = 490 rad/s, and the white velocity noise reaches the
derivative action with 0.49 of its standard deviation. The trade is stark because
the loop's own bandwidth (3a) is already a sixth of the 1 kHz Nyquist rate: a filter
that "barely" changes the margin (-3 deg, 20a) would pass 0.81 of the noise.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem
from scipy.optimize import brentq

from armlab.errors import ArmlabInputError

#: the phase margin the velocity filter may leave the tracking loop, deg
PHASE_MARGIN_FLOOR_DEG = 45.0


@dataclass(frozen=True)
class VelocityFilter:
    """``order`` first-order stages at ``cutoff`` rad/s, sampled every ``period`` s."""

    cutoff: float
    period: float
    order: int = 1

    def __post_init__(self):
        if self.order not in (1, 2):
            raise ArmlabInputError(f"velocity filter order must be 1 or 2, got {self.order!r}")
        if not (math.isfinite(self.cutoff) and self.cutoff > 0):
            raise ArmlabInputError(f"velocity filter cutoff must be > 0 rad/s, "
                                   f"got {self.cutoff!r}")

    @property
    def pole(self) -> float:
        """lam = exp(-w_f T) of each stage."""
        return math.exp(-self.cutoff * self.period)

    def response(self, z):
        """F(z) = ((1 - lam) z / (z - lam))^order."""
        lam = self.pole
        return ((1.0 - lam) * z / (z - lam)) ** self.order

    def noise_gain(self) -> float:
        """Standard deviation of the output under unit white input (the root of the
        sum of the squared impulse response)."""
        lam = self.pole
        if self.order == 1:
            return math.sqrt((1.0 - lam) / (1.0 + lam))
        return math.sqrt((1.0 - lam) ** 4 * (1.0 + lam * lam) / (1.0 - lam * lam) ** 3)

    def apply(self, x) -> np.ndarray:
        """The filter over samples x (K, n), at rest before the first (a reference for
        the compiled loop's filter)."""
        y = np.asarray(x, dtype=float)
        lam = self.pole
        for _ in range(self.order):
            out, state = np.empty_like(y), np.zeros(y.shape[1:])
            for k in range(y.shape[0]):
                state = lam * state + (1.0 - lam) * y[k]
                out[k] = state
            y = out
        return y

    def describe(self) -> dict:
        return {"cutoff_rad_s": self.cutoff, "order": self.order, "pole": self.pole,
                "noise_gain": self.noise_gain()}


class VelocityFilterSystem(LeafSystem):
    """The filter between the velocity sensor and a sampled law, as a Drake system.

    At every t_k its output is [q; y_k], y_k the cascade of
    :meth:`VelocityFilter.apply` on the velocity at its input: the stages' states
    hold y_{k-1} until the update at t_k, and the output is computed from them and the
    present input (direct feedthrough), so a law sampled at the same t_k reads y_k, as
    in the compiled loop. States at rest (zero) before t = 0.

    Ports: measured_state (input, 2n), filtered_state (output, 2n).
    """

    def __init__(self, filt: VelocityFilter, n: int):
        super().__init__()
        self._lam, self._order, self._n = filt.pole, filt.order, n
        self._in = self.DeclareVectorInputPort("measured_state", 2 * n)
        self._x = self.DeclareDiscreteState(BasicVector(np.zeros(filt.order * n)))
        self.DeclareVectorOutputPort("filtered_state", BasicVector(2 * n), self._calc,
                                     prerequisites_of_calc={self.all_sources_ticket()})
        self.DeclarePeriodicDiscreteUpdateEvent(filt.period, 0.0, self._update)

    def _stages(self, context) -> np.ndarray:
        """The stages' outputs at the present input: (order, n)."""
        n, lam = self._n, self._lam
        prev = context.get_discrete_state(self._x).value().reshape(self._order, n)
        x = self._in.Eval(context)[n:]
        out = np.empty_like(prev)
        for j in range(self._order):
            x = out[j] = lam * prev[j] + (1.0 - lam) * x
        return out

    def _calc(self, context, output):
        x = self._in.Eval(context)
        output.SetFromVector(np.concatenate([x[:self._n], self._stages(context)[-1]]))

    def _update(self, context, discrete_state):
        discrete_state.get_mutable_vector(self._x).SetFromVector(self._stages(context).ravel())


def _loop(kp, kd, ki, period, filt):
    def L(w):
        z = np.exp(1j * w * period)
        T = period
        F = 1.0 if filt is None else filt.response(z)
        return kd * F * T / (z - 1) + (kp + ki * T / (z - 1)) * T * T * (z + 1) / (2 * (z - 1) ** 2)
    return L


def loop_phase_margin(kp: float, kd: float, ki: float, period: float,
                      filt: VelocityFilter | None = None) -> tuple[float, float]:
    """(crossover rad/s, phase margin deg) of one joint's sampled loop L(z) (module
    docstring), at its first gain crossover below the Nyquist rate."""
    L = _loop(kp, kd, ki, period, filt)
    w = np.geomspace(1e-3 * math.sqrt(kp), math.pi / period * (1 - 1e-9), 4000)
    g = np.log(np.abs(L(w)))
    i = np.flatnonzero(np.diff(np.sign(g)))
    if i.size == 0:
        raise ArmlabInputError("the tracking loop has no gain crossover below the Nyquist rate")
    wc = brentq(lambda x: math.log(abs(L(x))), w[i[0]], w[i[0] + 1], xtol=1e-10)
    pm = (math.degrees(np.angle(L(wc))) + 360.0) % 360.0 - 180.0   # in (-180, 180]
    return float(wc), float(pm)


@functools.lru_cache(maxsize=32)
def cutoff_for_phase_margin(kp: float, kd: float, ki: float, period: float, order: int = 1,
                            floor_deg: float = PHASE_MARGIN_FLOOR_DEG) -> float:
    """The cutoff (rad/s) at which the filter leaves the loop ``floor_deg`` of phase
    margin (the lowest such: the margin rises with the cutoff)."""
    pm0 = loop_phase_margin(kp, kd, ki, period)[1]
    if pm0 <= floor_deg:
        raise ArmlabInputError(f"the tracking loop's phase margin {pm0:.1f} deg is already "
                               f"<= {floor_deg} deg: no room for a velocity filter")

    def excess(log_w):
        f = VelocityFilter(math.exp(log_w), period, order)
        return loop_phase_margin(kp, kd, ki, period, f)[1] - floor_deg

    lo, hi = math.log(0.1 * kd), math.log(0.999 * math.pi / period)
    if excess(hi) <= 0:
        raise ArmlabInputError("no velocity filter below the Nyquist rate keeps the "
                               f"tracking loop's phase margin at {floor_deg} deg")
    return float(math.exp(brentq(excess, lo, hi, xtol=1e-9)))


def drive_filter(kp: float, kd: float, ki: float, period: float,
                 order: int = 1) -> VelocityFilter:
    """The filter of :func:`cutoff_for_phase_margin` at :data:`PHASE_MARGIN_FLOOR_DEG`."""
    return VelocityFilter(cutoff_for_phase_margin(float(kp), float(kd), float(ki),
                                                  float(period), int(order)), period, order)
