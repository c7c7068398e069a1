"""Discrete-time multivariable gradient extremum seeking (2.26)-(2.30) as a Drake LeafSystem.

The scheme of Fig. 2.7, in the iteration domain l (one Drake time unit per
iteration):

* washout (2.27): y = W(z)[E], W(z) = (z - 1)/(z + h), realized as
  w(l+1) = -h w(l) + E(l), y(l) = E(l) - (1 + h) w(l);
* demodulation (2.27), (2.30): zeta_k = (2/a_k) cos(omega_k l - phi_k) y;
* integrator (2.26): Bhat(l+1) = Proj[Bhat(l) - eps K zeta(l)];
* dither (2.28)-(2.29): B(l) = Bhat(l) + a_k cos(omega_k l).

Averaging (Sec. 2.5): zeta_k averages to g_k Re{e^{j phi_k} W(e^{j omega_k})}, g the
gradient, so the design needs Re{e^{j phi_k} W(e^{j omega_k})} > 0 (Theorem 1); with
phi_k = -arg W(e^{j omega_k}) it equals |W(e^{j omega_k})|. :class:`ESDesign` checks
every condition of the seed when the system is built and rejects a bad design with
one line naming the bad value.

Projection: Bhat stays in [lower + a, upper - a], so every probed B = Bhat + S lies
within the bounds (2.15)-(2.16) (the cost is never evaluated outside them).

Stopping rule: every ``window`` iterations (one period of the dithers' fundamental
frequency, i.e. the common period of all cos(omega_k l)), the running mean of E over
the last window is compared with the previous one; the run stops (Drake
``EventStatus.ReachedTermination``) when the mean changed by less than ``tol_E``
(relative) and Bhat moved by less than ``tol_B`` (normalized units, infinity norm)
over the window, or after ``max_iterations``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from fractions import Fraction

import numpy as np
from pydrake.systems.framework import BasicVector, EventStatus, LeafSystem

from armlab.errors import ArmlabInputError
from armlab.validation import as_vector

#: Default dither frequencies omega_k = b_k pi: multiples of 0.02 pi, so their common
#: period is 100 iterations; chosen (by an exhaustive search over such sets) so that
#: every frequency is at least 0.04 pi away from every other one and from every
#: intermodulation product 2 omega_i, omega_i +- omega_j (folded to [0, pi]): the
#: demodulated cross terms then beat with periods <= 50 iterations and average out
#: within one window instead of biasing the gradient estimate.
DEFAULT_B_FREQ = (0.36, 0.40, 0.44, 0.48, 0.54, 0.60, 0.64)


def washout_response(omega, h):
    """W(e^{j omega}) for W(z) = (z - 1)/(z + h)."""
    z = np.exp(1j * np.asarray(omega, dtype=float))
    return (z - 1.0) / (z + h)


def _fold(b):
    b = abs(b) % 2.0
    return 2.0 - b if b > 1.0 else b


@dataclass
class ESDesign:
    """Parameters of (2.26)-(2.30), in the optimizer's (normalized) units.

    Attributes:
        lower, upper: bounds of B (normalized, (2.25)).
        B0: initial estimate Bhat(0).
        a: dither amplitudes a_k > 0.
        b: omega_k / pi, distinct rationals with |b_k| in (0, 1).
        h: washout pole, 0 < h < 1.
        gain: eps K (diagonal), > 0.
        phi: demodulation phases; default -arg W(e^{j omega_k}).
        tol_E, tol_B: stopping rule (see the module docstring).
        max_iterations: iteration cap.
        window: running-mean window (default: the common period of the dithers).
    """

    lower: np.ndarray
    upper: np.ndarray
    B0: np.ndarray
    a: np.ndarray
    b: np.ndarray
    h: float
    gain: np.ndarray
    phi: np.ndarray | None = None
    tol_E: float = 1e-5
    tol_B: float = 0.5
    max_iterations: int = 4000
    window: int | None = None
    warnings: list = field(default_factory=list)

    def __post_init__(self):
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
        lo, hi = self.lower + self.a, self.upper - self.a
        bad = np.flatnonzero(lo > hi)
        if bad.size:
            k = bad[0]
            raise ArmlabInputError(f"ES dither a[{k}] = {float(self.a[k])!r} does not fit in the "
                                   f"bounds [{self.lower[k]:g}, {self.upper[k]:g}]")
        out = np.flatnonzero((self.B0 < self.lower) | (self.B0 > self.upper))
        if out.size:
            k = out[0]
            raise ArmlabInputError(f"ES B0[{k}] = {float(self.B0[k])!r} is outside "
                                   f"[{self.lower[k]:g}, {self.upper[k]:g}]")
        if self.window is None:
            # one period of the fundamental (the common period of all cos(omega_k l));
            # if that is impractically long, one period of the slowest dither
            period = _common_period(self.b)
            self.window = int(period if period <= 1000
                              else math.ceil(2.0 / float(np.min(np.abs(self.b)))))
        if self.window < 1:
            raise ArmlabInputError(f"ES window must be >= 1, got {self.window!r}")
        self.warnings = self.warnings or _intermodulation_warnings(self.b)

    @property
    def n(self) -> int:
        return self.lower.size

    def dither(self, l):
        """S(l) of (2.29)."""
        return self.a * np.cos(np.pi * self.b * l)

    def demodulation(self, l):
        """M(l) of (2.30)."""
        return (2.0 / self.a) * np.cos(np.pi * self.b * l - self.phi)

    def averaged_gain(self) -> np.ndarray:
        """eps K_k Re{e^{j phi_k} W(e^{j omega_k})}: the averaged gradient step (2.59)."""
        return self.gain * self.re_phase

    def describe(self) -> dict:
        return {"a": self.a.tolist(), "omega_over_pi": self.b.tolist(), "h": self.h,
                "phi_rad": self.phi.tolist(), "eps_K": self.gain.tolist(),
                "re_phase_condition": self.re_phase.tolist(),
                "averaged_gain": self.averaged_gain().tolist(), "window": self.window,
                "tol_E": self.tol_E, "tol_B": None if math.isinf(self.tol_B) else self.tol_B,
                "max_iterations": self.max_iterations, "warnings": list(self.warnings)}


def _broadcast(name, x, n):
    arr = np.asarray(x, dtype=float)
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    return as_vector(name, arr, n)


def _common_period(b) -> int:
    """Smallest L >= 1 with b_k L even for every k (cos(b_k pi l) all repeat)."""
    L = 1
    for bk in b:
        f = Fraction(float(abs(bk))).limit_denominator(10000)
        # b L = 2 m  <=>  L multiple of 2 q / gcd(2 q, p) with b = p / q
        need = (2 * f.denominator) // math.gcd(2 * f.denominator, f.numerator)
        L = L * need // math.gcd(L, need)
    return L


def _intermodulation_warnings(b) -> list[str]:
    """Frequencies that coincide with 2 omega_i or omega_i +- omega_j of two others.

    Not a condition of Theorem 1, but such a coincidence leaves a DC term from the
    quadratic part of the map after demodulation: an O(a) bias of the estimate.
    """
    b = [abs(float(x)) for x in b]
    out = []
    for k, bk in enumerate(b):
        others = [i for i in range(len(b)) if i != k]
        for ii, i in enumerate(others):
            for j in others[ii:]:
                combos = [("+", _fold(b[i] + b[j]))]
                if i != j:
                    combos.append(("-", _fold(b[i] - b[j])))
                for label, s in combos:
                    if abs(s - bk) < 1e-9:
                        out.append(f"omega[{k}] = omega[{i}] {label} omega[{j}] (folded): "
                                   "the gradient estimate is biased by O(a)")
    return out


class ExtremumSeeker(LeafSystem):
    """(2.26)-(2.30) as a discrete system with one update per iteration (period 1).

    Ports:
        cost (input, size 1): E(l) = J(B(l)).
        B (output, size n): the probe Bhat(l) + S(l).
        B_hat (output, size n): the estimate.
        running_mean (output, size 1): mean of E over the last ``window`` iterations.

    State (one discrete group): [Bhat (n), w (washout), l, E ring buffer (window),
    previous window mean, Bhat at the previous window (n), stop flag].
    """

    def __init__(self, design: ESDesign):
        super().__init__()
        self.design = design
        n, P = design.n, design.window
        self._n, self._P = n, P
        self._lo = design.lower + design.a
        self._hi = design.upper - design.a
        self._omega = np.pi * design.b
        self._two_over_a = 2.0 / design.a
        x0 = np.zeros(n + 2 + P + 1 + n + 1)
        x0[:n] = np.clip(design.B0, self._lo, self._hi)
        x0[n + 3 + P:n + 3 + P + n] = x0[:n]
        self._state = self.DeclareDiscreteState(BasicVector(x0))
        self.DeclareVectorInputPort("cost", 1)
        self.DeclareVectorOutputPort("B", n, self._calc_B,
                                     prerequisites_of_calc={self.xd_ticket()})
        self.DeclareVectorOutputPort("B_hat", n, self._calc_B_hat,
                                     prerequisites_of_calc={self.xd_ticket()})
        self.DeclareVectorOutputPort("running_mean", 1, self._calc_mean,
                                     prerequisites_of_calc={self.xd_ticket()})
        self.DeclarePeriodicDiscreteUpdateEvent(1.0, 0.0, self._update)

    # -- layout of the state vector ------------------------------------------------
    def _split(self, x):
        n, P = self._n, self._P
        return (x[:n], x[n], int(round(x[n + 1])), x[n + 2:n + 2 + P], x[n + 2 + P],
                x[n + 3 + P:n + 3 + P + n], x[n + 3 + P + n])

    def _calc_B(self, context, output):
        x = context.get_discrete_state(self._state).value()
        Bhat, _, l, *_ = self._split(x)
        output.SetFromVector(Bhat + self.design.dither(l))

    def _calc_B_hat(self, context, output):
        output.SetFromVector(context.get_discrete_state(self._state).value()[:self._n])

    def _calc_mean(self, context, output):
        x = context.get_discrete_state(self._state).value()
        _, _, l, buf, *_ = self._split(x)
        m = min(l, self._P)
        output.SetFromVector([buf[:m].mean() if m else np.nan])

    def _update(self, context, discrete_state):
        d = self.design
        n, P = self._n, self._P
        x = context.get_discrete_state(self._state).value().copy()
        if x[n + 3 + P + n] > 0:
            return EventStatus.ReachedTermination(self, "ES stopped")
        l = int(x[n + 1])
        E = float(self.get_input_port(0).Eval(context)[0])
        if not math.isfinite(E):
            return EventStatus.Failed(self, f"cost is not finite at iteration {l}")
        w = E / (1.0 + d.h) if l == 0 else x[n]  # washout at rest at l = 0: y(0) = 0
        y = E - (1.0 + d.h) * w
        x[n] = -d.h * w + E
        # (2.26)-(2.27), (2.30): Bhat <- Proj[Bhat - eps K M(l) y]
        zeta = self._two_over_a * np.cos(self._omega * l - d.phi) * y
        x[:n] = np.minimum(np.maximum(x[:n] - d.gain * zeta, self._lo), self._hi)
        x[n + 2 + l % P] = E
        l += 1
        x[n + 1] = l
        stop = False
        if l % P == 0:
            mean = float(x[n + 2:n + 2 + P].mean())
            if l >= 2 * P:
                prev_mean = x[n + 2 + P]
                dE = abs(mean - prev_mean) / max(abs(mean), 1e-300)
                dB = float(np.max(np.abs(x[:n] - x[n + 3 + P:n + 3 + P + n])))
                stop = dE <= d.tol_E and dB <= d.tol_B
            x[n + 2 + P] = mean
            x[n + 3 + P:n + 3 + P + n] = x[:n]
        if stop or l >= d.max_iterations:
            x[n + 3 + P + n] = 1.0
        discrete_state.get_mutable_vector(self._state).SetFromVector(x)
        if x[n + 3 + P + n] > 0:
            return EventStatus.ReachedTermination(self, "ES stopped")
        return EventStatus.Succeeded()

    def iterations(self, context) -> int:
        return self._split(context.get_discrete_state(self._state).value())[2]

    def stopped(self, context) -> bool:
        return self._split(context.get_discrete_state(self._state).value())[6] > 0


class StaticMap(LeafSystem):
    """A static map B -> J(B) as a system (the cost block of Fig. 2.7).

    Ports:
        B (input, size n); cost (output, size 1). The output is cached by Drake, so
        each probe is evaluated once.
    """

    def __init__(self, fn, n: int):
        super().__init__()
        self._fn = fn
        self.evaluations = 0
        self.DeclareVectorInputPort("B", n)
        self.DeclareVectorOutputPort("cost", 1, self._calc)

    def _calc(self, context, output):
        self.evaluations += 1
        output.SetFromVector([float(self._fn(self.get_input_port(0).Eval(context)))])


@dataclass
class ESResult:
    B_hat: np.ndarray
    iterations: int
    evaluations: int
    stopped: str
    history_B: np.ndarray
    history_B_hat: np.ndarray
    history_E: np.ndarray
    history_mean: np.ndarray
    wall_s: float
    outcome: dict


def make_es_diagram(design: ESDesign, fn):
    """Fig. 2.7 as a Diagram: ExtremumSeeker <-> StaticMap(fn), with named loggers.

    Returns:
        (diagram, parts) with parts = dict(es, cost, log_B, log_B_hat, log_cost, log_mean).
    """
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import LogVectorOutput

    builder = DiagramBuilder()
    es = builder.AddNamedSystem("extremum_seeker", ExtremumSeeker(design))
    cost = builder.AddNamedSystem("cost", StaticMap(fn, design.n))
    builder.Connect(es.GetOutputPort("B"), cost.get_input_port(0))
    builder.Connect(cost.get_output_port(0), es.get_input_port(0))
    logs = {}
    for name, port in (("log_B", es.GetOutputPort("B")), ("log_B_hat", es.GetOutputPort("B_hat")),
                       ("log_cost", cost.get_output_port(0)),
                       ("log_mean", es.GetOutputPort("running_mean"))):
        logger = LogVectorOutput(port, builder, publish_period=1.0)
        logger.set_name(name)
        logs[name] = logger
    builder.ExportOutput(es.GetOutputPort("B_hat"), "B_hat")
    diagram = builder.Build()
    diagram.set_name("extremum_seeking")
    return diagram, {"es": es, "cost": cost, **logs}


def run_es(design: ESDesign, fn, progress=None) -> ESResult:
    """Run the ES diagram until its stopping rule (or the iteration cap) ends it."""
    import time

    from armlab.diagrams.simulate import run_simulation

    diagram, parts = make_es_diagram(design, fn)
    es = parts["es"]
    start = time.perf_counter()
    simulator = None
    outcome = None
    # advance in chunks of one window so a progress bar can follow; the ES system's
    # own termination event stops the run as soon as the stopping rule holds
    # (the update itself fails on a non-finite cost, and projection bounds Bhat, so no
    # per-step watch is needed)
    chunk = float(design.window)
    while True:
        outcome, simulator = run_simulation(diagram, chunk, (), simulator=simulator)
        ctx = es.GetMyContextFromRoot(simulator.get_context())
        if progress is not None:
            progress(es.iterations(ctx))
        if outcome.status != "ok" or es.stopped(ctx):
            break
    wall = time.perf_counter() - start
    root = simulator.get_context()
    ctx = es.GetMyContextFromRoot(root)

    def data(name):
        log = parts[name].FindLog(root)
        return log.sample_times(), log.data().T

    _, hB = data("log_B")
    _, hBh = data("log_B_hat")
    _, hE = data("log_cost")
    _, hM = data("log_mean")
    it = es.iterations(ctx)
    reason = ("diverged: " + str(outcome.reason) if outcome.status != "ok" else
              "iteration cap" if it >= design.max_iterations else "stopping rule")
    return ESResult(es.GetOutputPort("B_hat").Eval(ctx).copy(), it, parts["cost"].evaluations,
                    reason, hB, hBh, hE[:, 0], hM[:, 0], wall, outcome.as_dict())


# -- the design used on the energy map (documented in README "Energy") -------------
#: dither amplitude, normalized units (2.25): 0.77 % of the narrowest B_n range
DEFAULT_AMPLITUDE = 10.0
#: washout pole of W(z) = (z - 1)/(z + h)
DEFAULT_H = 0.5
#: time-scale separation: the averaged estimate moves at most SIGMA dither amplitudes
#: per iteration at the start (kappa * |grad J(B0)|_inf = SIGMA * a). The ES lost the
#: separation (estimate thrown to the bounds) at SIGMA = 0.5 on the test quadratic
#: (tests/optimization/test_extremum_seeking.py) and at SIGMA ~ 0.8 on the energy map;
#: 0.35 keeps a margin of 30 % below the smaller of the two.
DEFAULT_SIGMA = 0.35
DEFAULT_MAX_ITERATIONS = 8000


def es_design_for(B0, lower, upper, gradient_scale, a=DEFAULT_AMPLITUDE, h=DEFAULT_H,
                  sigma=DEFAULT_SIGMA, kappa=None, phases=None, b=DEFAULT_B_FREQ,
                  max_iterations=DEFAULT_MAX_ITERATIONS, tol_E=1e-5) -> ESDesign:
    """The ES design used on the energy maps (all in normalized units).

    eps K_k = kappa / |W(e^{j omega_k})| and phi_k = -arg W(e^{j omega_k}), so that
    Re{e^{j phi} W} = |W| and the averaged system (2.59) is
    Btilde(l+1) = (I - kappa H) Btilde for every coordinate alike. kappa (unless
    given) is sigma * a / gradient_scale: time-scale separation, the averaged
    estimate moving at most sigma dither amplitudes per iteration at the start, so the
    dither, not the estimate's own motion, dominates what the washout passes. The
    stopping rule watches the running mean of J only (tol_B = inf): a coordinate that
    barely changes J (W2's B) wanders within the ripple without mattering.
    """
    b = np.asarray(b, dtype=float)
    if kappa is None:
        if not (math.isfinite(gradient_scale) and gradient_scale > 0):
            raise ArmlabInputError(f"ES gradient scale must be > 0, got {gradient_scale!r}")
        kappa = sigma * float(np.max(a)) / gradient_scale
    W = np.abs(washout_response(np.pi * b, h)) if 0 < h < 1 else np.ones_like(b)
    return ESDesign(lower=lower, upper=upper, B0=B0, a=a, b=b, h=h, gain=kappa / W,
                    phi=phases, tol_E=tol_E, tol_B=math.inf, max_iterations=max_iterations)
