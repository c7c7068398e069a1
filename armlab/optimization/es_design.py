"""Design of the discrete-time extremum seeking scheme (2.26)-(2.30): parameters, the
build-time checks of Theorem 1, the averaged-loop analysis that sets the gain, and the
designs used on the energy maps.

Two schemes share one :class:`ESDesign`:

* ``plain``: Fig. 2.7 as printed. The demodulated signal zeta (2.27) drives the
  integrator (2.26) directly; the estimate is projected so that every probe
  Bhat + S lies in the box ("center" projection).
* ``averaged`` (the default on the energy maps): the same washout, dither and
  demodulation, plus four elements, each with its reason:

  1. *Period averaging.* zeta is averaged over the common period P of the dithers
     before the integrator (an FIR low-pass, G(z) = (1/P) sum_{m<P} z^-m, in the place of
     the classic ES low-pass filter). Every omega_k is a multiple of 2 pi / P, so every
     beat term of (2.44)-(2.50) (C^-, S^-, C^+, S^+: frequencies omega_i +- omega_k != 0)
     and every harmonic of the map's quadratic part is annihilated exactly: what drives
     the integrator is the averaged gradient of (2.59), not the ripple around it.
  2. *Bounded update rate.* |Bhat_k(l+1) - Bhat_k(l)| <= sigma a_k: the estimate moves
     at most sigma dither amplitudes per iteration, wherever the gradient is large
     (the time-scale separation that averaging needs, enforced as a slew-rate limit
     instead of by a gain set once at B0; cf. Scheinker & Krstic, Systems & Control
     Letters 63 (2014), extremum seeking with bounded update rates).
  3. *Gain from the averaged loop.* With averaging, the averaged error system of one
     Hessian eigen-direction lambda is x(l+1) = x(l) - (kappa lambda / P) sum_{m<P}
     x(l-m); it is stable iff kappa lambda < mu_max(P) (:func:`averaged_loop_limit`,
     0.154 for P = 32). kappa0 = mu_max / (2 lambda_hat), a gain margin of 2 (6 dB)
     against the largest curvature |d^2 E / du_k^2| measured at B0 by 2n + 1 probes
     (:func:`estimate_map_scales`, counted as evaluations).
  4. *Gain adaptation.* Theorem 1 holds for eps < eps*, unknown. After every window
     the running mean of E is compared with the previous one: if it rose, the
     averaged descent failed (eps above eps*, or a kink in the map), eps K is halved;
     if it fell, eps K grows by 25 %. (The "bold driver" rule of step-size adaptation.)

  and the probe, not the estimate, is clipped to the box ("probe" projection): Bhat
  can sit on a bound, where 5 of the 7 energy-optimal B_i are. A clipped dither is a
  half-wave-rectified cosine: its fundamental keeps the sign of the gradient estimate
  (with half its size) and its other harmonics are even multiples of omega_k.

Frequencies (``averaged``): omega_k = m_k 2 pi / 32, m_k = 3, 5, ..., 15 (b_k = m_k / 16).
All m_k are odd, so every omega_i +- omega_j and every even harmonic of a clipped dither
(even multiples) differs from every omega_k by at least 2 pi / 32 (0.0625 pi): no DC
term from the quadratic part of the map or from a clipped probe reaches any
demodulator. P = 32 is the shortest common period with 7 such frequencies above the
lowest two bins (searched); the running mean and the stopping rule use it as window.

A Newton variant (``newton``) divides each component of the averaged gradient by an
online estimate of its curvature; see :func:`es_design_for`.

Coordinates (``averaged``): u = ln B. The S-curve (2.9) moves on the time scale
B^(-1/C), so a relative change of B is what changes the motion; in these coordinates
the energy map's gradient and curvature are of one size for every joint
(|dE/du| 0.26-0.52 J for the five joints on bounds at the optimum, where dE/dB_n spans
1.9e-4 to 7.5e-3 J), which the seed's normalization (2.25) is not: a scalar eps K then
suits every coordinate, and the dither a = 0.05 is a 5 % perturbation of each B_i.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from fractions import Fraction

import numpy as np

from armlab.errors import ArmlabInputError
from armlab.optimization.es_frequencies import (
    common_period,
    hessian_warnings,
    intermodulation_warnings,
    washout_response,
)
from armlab.validation import as_vector

#: omega_k / pi of the ``averaged`` scheme: odd multiples of 1/16 (period 32).
ODD_B_FREQ = (3 / 16, 5 / 16, 7 / 16, 9 / 16, 11 / 16, 13 / 16, 15 / 16)
#: omega_k / pi of the ``plain`` scheme (the first implementation): multiples of 0.02,
#: period 100, every omega_k >= 0.04 pi from every 2 omega_i, omega_i +- omega_j.
PLAIN_B_FREQ = (0.36, 0.40, 0.44, 0.48, 0.54, 0.60, 0.64)
DEFAULT_B_FREQ = ODD_B_FREQ
#: omega_k / pi of the ``newton`` scheme: m_k / 46 (period 92), the shortest period
#: (searched) whose 7 frequencies keep every 2 omega_k, the Hessian demodulation
#: frequency, apart from every omega_i, omega_i +- omega_j and 2 omega_j (j != k).
NEWTON_B_FREQ = (3 / 46, 4 / 46, 14 / 46, 21 / 46, 23 / 46, 30 / 46, 40 / 46)
#: Newton scheme: curvatures below this fraction of the largest are raised to it
#: (the step along a nearly flat coordinate is then bounded by the rate limit)
NEWTON_FLOOR = 0.1

SCHEMES = ("averaged", "plain", "newton")
COORDINATES = ("linear", "log")
PROJECTIONS = ("probe", "center")
AVERAGING = ("period", "none")

#: dither amplitude: ``averaged`` in u = ln B (5 % of B); ``plain`` in B_n units
DEFAULT_AMPLITUDE = {"averaged": 0.05, "plain": 10.0}
#: washout pole of W(z) = (z - 1)/(z + h)
DEFAULT_H = 0.5
#: time-scale separation: at most SIGMA dither amplitudes of motion per iteration.
#: ``plain``: enforced only at the start, through the gain (kappa |grad E(B0)|_inf =
#: SIGMA a); ``averaged``: enforced at every iteration as a rate limit.
DEFAULT_SIGMA = 0.35
#: gain adaptation per window: (growth after a fall of the mean, cut after a rise)
DEFAULT_ADAPT = (1.25, 0.5)
#: gain margin against the largest curvature measured at B0
GAIN_MARGIN = 2.0
DEFAULT_MAX_ITERATIONS = 8000
#: stopping rule: relative change of the window mean (the GA's TolFun, Sec. 2.5.3)
DEFAULT_TOL_E = 1e-6
#: noisy cost, settling phase (:mod:`armlab.optimization.extremum_seeking`): window
#: means of E whose trend is tested, and of uhat averaged, before ES may stop. 8: the
#: slope of 8 points is fitted with 6 degrees of freedom, and the average of 8
#: independent windows has about a third of the noise of one (1 / sqrt(8))
SETTLE_MIN_WINDOWS = 8


def _choice(name, value, options):
    if value not in options:
        raise ArmlabInputError(f"ES {name} must be one of {', '.join(options)}, got {value!r}")
    return value


@dataclass
class ESDesign:
    """Parameters of (2.26)-(2.30) and of the ``averaged`` additions.

    Attributes:
        lower, upper: bounds of B (the map's units; > 0 for log coordinates).
        B0: initial estimate Bhat(0).
        a: dither amplitudes a_k > 0, in the ES coordinates (B, or ln B).
        b: omega_k / pi, distinct rationals with |b_k| in (0, 1).
        h: washout pole, 0 < h < 1.
        gain: eps K (diagonal), > 0.
        phi: demodulation phases; default -arg W(e^{j omega_k}).
        coordinates: "linear" (u = B) or "log" (u = ln B).
        averaging: "period" (zeta averaged over the window) or "none" (2.26) as printed.
        slew: rate limit sigma (|Delta Bhat_k| <= sigma a_k per iteration) or None.
        adapt: (growth, cut) of eps K per window, or None (fixed gain).
        projection: "probe" (clip the probe; Bhat in the box) or "center" (Bhat in
            [lower + a, upper - a], probes unclipped).
        dither_cut: with adaptation, multiply the dither amplitude (and the rate limit)
            by this factor at every gain cut, down to ``dither_floor`` a (a decaying
            dither: a smaller O(a) neighbourhood once the gain has settled); None: fixed a.
        newton: divide each gradient estimate by a curvature estimate, demodulated at
            2 omega_k with N_k = (8/a_k^2) cos(2 omega_k l - psi_k) (Ghaffari, Krstic &
            Nesic, Automatica 48 (2012), diagonal part); ``curvature0`` (|.|) is used
            until the first window is full; ``newton_floor`` (see NEWTON_FLOOR).
        tol_E, tol_B: stopping rule (see :class:`ExtremumSeeker`).
        settle: a noisy cost: the first pass of the stopping test starts the settling
            phase (iterate averaging over ``settle_min_windows`` windows or more,
            until their E shows no significant descent; see :class:`ExtremumSeeker`).
        max_iterations: iteration cap.
        window: running-mean window (default: the common period of the dithers).
        design_evaluations: cost evaluations spent on the design (probes at B0).
    """

    lower: np.ndarray
    upper: np.ndarray
    B0: np.ndarray
    a: np.ndarray
    b: np.ndarray
    h: float
    gain: np.ndarray
    phi: np.ndarray | None = None
    coordinates: str = "linear"
    averaging: str = "none"
    slew: float | None = None
    adapt: tuple | None = None
    projection: str = "center"
    dither_cut: float | None = None
    dither_floor: float = 0.1
    newton: bool = False
    curvature0: np.ndarray | None = None
    newton_floor: float = NEWTON_FLOOR
    tol_E: float = 1e-5
    tol_B: float = 0.5
    max_iterations: int = 4000
    settle: bool = False
    settle_min_windows: int = SETTLE_MIN_WINDOWS
    window: int | None = None
    design_evaluations: int = 0
    notes: dict = field(default_factory=dict)
    warnings: list = field(default_factory=list)

    def __post_init__(self):
        self._check_vectors()
        self._check_frequencies()
        self._set_phases()
        self._check_bounds()
        self._set_window_and_scheme()

    def _check_vectors(self) -> None:
        _choice("coordinates", self.coordinates, COORDINATES)
        _choice("averaging", self.averaging, AVERAGING)
        _choice("projection", self.projection, PROJECTIONS)
        self.lower = as_vector("lower", self.lower)
        n = self.lower.size
        self.upper = as_vector("upper", self.upper, n)
        self.B0 = as_vector("B0", self.B0, n)
        self.a = _broadcast("a", self.a, n)
        self.b = _broadcast("b (omega/pi)", self.b, n)
        self.gain = _broadcast("gain", self.gain, n)
        if not (isinstance(self.h, (int, float)) and math.isfinite(self.h) and 0 < self.h < 1):
            raise ArmlabInputError(f"ES washout pole h must satisfy 0 < h < 1, got {self.h!r}")
        for name in ("a", "gain"):
            x = getattr(self, name)
            bad = np.flatnonzero(x <= 0)
            if bad.size:
                raise ArmlabInputError(f"ES {name}[{bad[0]}] = {float(x[bad[0]])!r} must be > 0")
        if self.slew is not None and not (math.isfinite(self.slew) and self.slew > 0):
            raise ArmlabInputError(f"ES rate limit sigma must be > 0, got {self.slew!r}")
        if self.adapt is not None:
            grow, cut = self.adapt
            if not (grow >= 1.0 and 0.0 < cut < 1.0):
                raise ArmlabInputError(f"ES gain adaptation (growth, cut) must satisfy growth >= 1"
                                       f" and 0 < cut < 1, got {self.adapt!r}")
        if self.dither_cut is not None and not (0 < self.dither_cut <= 1
                                                and 0 < self.dither_floor <= 1):
            raise ArmlabInputError(f"ES dither cut must be in (0, 1] with a floor in (0, 1], got "
                                   f"{self.dither_cut!r}, {self.dither_floor!r}")

    def _check_frequencies(self) -> None:
        n = self.lower.size
        for k, bk in enumerate(self.b):
            if not 0 < abs(bk) < 1:
                raise ArmlabInputError(
                    f"ES frequency b[{k}] = omega/pi = {float(bk)!r} must satisfy 0 < |b| < 1")
            frac = Fraction(float(bk)).limit_denominator(10000)
            if abs(float(frac) - bk) > 1e-12:
                raise ArmlabInputError(f"ES frequency b[{k}] = {float(bk)!r} is not a rational "
                                       "p/q with q <= 10000")
        for i in range(n):
            for j in range(i + 1, n):
                if abs(abs(self.b[i]) - abs(self.b[j])) < 1e-12:
                    raise ArmlabInputError(
                        f"ES frequencies must be distinct: b[{i}] = b[{j}] = {float(self.b[i])!r}")

    def _set_phases(self) -> None:
        n = self.lower.size
        W = washout_response(np.pi * self.b, self.h)
        if self.phi is None:
            self.phi = -np.angle(W)
        self.phi = _broadcast("phi", self.phi, n)
        re = np.real(np.exp(1j * self.phi) * W)
        bad = np.flatnonzero(re <= 0)
        if bad.size:
            k = bad[0]
            raise ArmlabInputError(
                f"ES phase phi[{k}] = {float(self.phi[k]):.4g} rad violates "
                f"Re{{e^(j phi) W(e^(j omega))}} > 0 (it is {re[k]:.3g} at omega = "
                f"{float(self.b[k]):g} pi, h = {self.h:g})")
        self.re_phase = re

    def _check_bounds(self) -> None:
        if self.coordinates == "log":
            for name in ("lower", "B0"):
                x = getattr(self, name)
                bad = np.flatnonzero(x <= 0)
                if bad.size:
                    raise ArmlabInputError(f"ES {name}[{bad[0]}] = {float(x[bad[0]])!r} must be > 0"
                                           " in log coordinates")
        out = np.flatnonzero((self.B0 < self.lower) | (self.B0 > self.upper))
        if out.size:
            k = out[0]
            raise ArmlabInputError(f"ES B0[{k}] = {float(self.B0[k])!r} is outside "
                                   f"[{self.lower[k]:g}, {self.upper[k]:g}]")
        ulo, uhi = self.to_u(self.lower), self.to_u(self.upper)
        bad = np.flatnonzero(ulo + self.a > uhi - self.a)
        if bad.size:
            k = bad[0]
            raise ArmlabInputError(f"ES dither a[{k}] = {float(self.a[k])!r} does not fit in the "
                                   f"bounds [{self.lower[k]:g}, {self.upper[k]:g}]")

    def _set_window_and_scheme(self) -> None:
        n = self.lower.size
        if self.window is None:
            # one period of the fundamental (the common period of all cos(omega_k l));
            # if that is impractically long, one period of the slowest dither
            period = common_period(self.b)
            self.window = int(period if period <= 1000
                              else math.ceil(2.0 / float(np.min(np.abs(self.b)))))
        if self.settle and not int(self.settle_min_windows) >= 3:
            raise ArmlabInputError(f"ES settling needs >= 3 windows (a slope and its noise), "
                                   f"got {self.settle_min_windows!r}")
        if self.window < 1:
            raise ArmlabInputError(f"ES window must be >= 1, got {self.window!r}")
        if self.newton:
            if self.averaging != "period":
                raise ArmlabInputError("ES Newton scheme needs averaging = 'period' (the "
                                       "curvature is a window mean)")
            c0 = np.ones(n) if self.curvature0 is None else self.curvature0
            self.curvature0 = np.abs(_broadcast("curvature0", c0, n))
            W2 = washout_response(2 * np.pi * self.b, self.h)
            if np.any(np.abs(W2) < 1e-12):
                raise ArmlabInputError("ES Newton scheme: W(e^(2 j omega)) vanishes")
            self.psi = -np.angle(W2)
            self.W2_abs = np.abs(W2)
        self.warnings = self.warnings or (intermodulation_warnings(
            self.b, rectified=self.projection == "probe")
            + (hessian_warnings(self.b) if self.newton else []))

    @property
    def n(self) -> int:
        return self.lower.size

    def to_u(self, B):
        """Map units -> ES coordinates."""
        B = np.asarray(B, dtype=float)
        return np.log(B) if self.coordinates == "log" else B

    def from_u(self, u):
        """ES coordinates -> map units."""
        u = np.asarray(u, dtype=float)
        return np.exp(u) if self.coordinates == "log" else u

    def dither(self, l):
        """S(l) of (2.29), in the ES coordinates."""
        return self.a * np.cos(np.pi * self.b * l)

    def demodulation(self, l):
        """M(l) of (2.30)."""
        return (2.0 / self.a) * np.cos(np.pi * self.b * l - self.phi)

    def averaged_gain(self) -> np.ndarray:
        """eps K_k Re{e^{j phi_k} W(e^{j omega_k})}: the averaged gradient step (2.59)."""
        return self.gain * self.re_phase

    def describe(self) -> dict:
        return {"coordinates": self.coordinates, "averaging": self.averaging,
                "newton": self.newton,
                "projection": self.projection, "rate_limit_sigma": self.slew,
                "gain_adaptation": None if self.adapt is None else list(self.adapt),
                "dither_cut": self.dither_cut,
                "a": self.a.tolist(), "omega_over_pi": self.b.tolist(), "h": self.h,
                "phi_rad": self.phi.tolist(), "eps_K": self.gain.tolist(),
                "re_phase_condition": self.re_phase.tolist(),
                "averaged_gain": self.averaged_gain().tolist(), "window": self.window,
                "tol_E": self.tol_E, "tol_B": None if math.isinf(self.tol_B) else self.tol_B,
                "max_iterations": self.max_iterations,
                **({"settling_min_windows": int(self.settle_min_windows)}
                   if self.settle else {}),
                "design_evaluations": self.design_evaluations, **self.notes,
                "warnings": list(self.warnings)}


def _broadcast(name, x, n):
    arr = np.asarray(x, dtype=float)
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    return as_vector(name, arr, n)
