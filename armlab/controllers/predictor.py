"""Numerical predictors of P(t) = X(t + D), (3.8)/(3.11), for the sampled arm.

The controller runs every Ts and the delay is D = N Ts, so the inputs that act on the
arm over [t_k, t_k + D) are the N torques already sent, U_{k-N} ... U_{k-1}, each held
for one period. Two schemes, chosen by name (:func:`make_predictor`):

* ``"rollout"`` (:class:`RolloutPredictor`): integrate the model from the measured
  X(t_k) over the buffer of sent inputs, N periods, ``substeps`` steps of a chosen
  method per period. Cost O(N) model evaluations per control step.
* ``"integral"`` (:class:`IntegralPredictor`): (3.8) itself, evaluated recursively:

      P(t_k) = X(t_k) + int_{t_k - D}^{t_k} f(P(theta), U(theta)) dtheta
             = X(t_k) + sum_{j = k-N}^{k-1} I_j,

  where I_j is the integral of f(P(theta), U_j) over one period, starting from the
  past prediction P(t_j) (P(theta) obeys dP/dtheta = f(P, U) there, (3.17) and
  (3.35)). A window of the last N increments and their running sum make a step O(1):
  one new increment (one step of ``method`` from P(t_{k-1}) under U_{k-1}) enters and
  the oldest leaves. The initial window over theta in [-D, 0] is (3.9): a roll-out
  from X(0) through the initial contents of the delay line. As printed the recursion
  is numerically unstable; ``resync`` re-anchors it (see :class:`IntegralPredictor`).

Both work on the controller's model (an :class:`armlab.models.dynamics.ArmDynamics`,
exact or perturbed), with one of two backends:

* ``"compiled"`` (default): one predictor step is one Numba call
  (:mod:`armlab.controllers.predictor_kernels`: buffer push, S1 spring, damping, the
  compiled articulated-body algorithm :mod:`armlab.models.compiled_aba`, the
  integration loop); about 2 us per model evaluation.
* ``"python"``: the reference, NumPy around Pinocchio's ABA with the S1 spring added
  as a scalar: about 5 us per model evaluation. The compiled kernels repeat its
  operations one for one; the two agree to the ABA's round-off (tests).

State lives in the Drake context (the controller's discrete state), as a flat vector
whose layout each predictor defines; ``step(s, x, u_last)`` updates it in place and
returns P.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from armlab.errors import ArmlabInputError
from armlab.validation import positive_float, positive_int

PREDICTORS = ("none", "rollout", "integral")
METHODS = ("euler", "symplectic_euler", "heun", "midpoint", "rk4", "heun2")
BACKENDS = ("compiled", "python")
DEFAULT_BACKEND = "compiled"
#: Defaults chosen by the step-size study (README, ``armlab delay study``).
DEFAULT_ROLLOUT_METHOD = "heun2"
DEFAULT_ROLLOUT_SUBSTEPS = 1
DEFAULT_INTEGRAL_METHOD = "rk4"


def spring_term_function(params):
    """The S1 spring's share of G_2 as a closure of one float, constants folded
    (the formula of :func:`armlab.models.spring.spring_gravity_term_scalar`, which the
    tests require it to equal)."""
    import math

    if params is None:
        return None
    c0, sign = 0.5 * math.pi, float(params.psi_sign)
    a2b2, two_ab = params.a * params.a + params.b * params.b, 2.0 * params.a * params.b
    k, x0 = -params.psi_sign * params.k_eq * params.a * params.b, params.x0
    cos, sin, sqrt = math.cos, math.sin, math.sqrt

    def term(q2: float) -> float:
        th = c0 + sign * q2
        length = sqrt(a2b2 - two_ab * cos(th))
        return k * (x0 - length) * sin(th) / length

    return term


class ArmModel:
    """f(X, U) of (3.1) for one arm, the fast way (Pinocchio ABA + scalar spring)."""

    def __init__(self, dyn):
        if not dyn.native_order:
            raise ArmlabInputError("the predictor needs a one-chain model (joint order "
                                   "identity)")
        self.dyn = dyn
        self.n = dyn.n
        self._model, self._data = dyn.model, dyn.data
        self._spring = spring_term_function(dyn.spring)
        self._s1 = dyn.spring_indices[0] if dyn.spring_indices else 0
        self._damping = dyn.damping if dyn.options.damping else None

    def accel(self, q, v, tau) -> np.ndarray:
        """qdd = M^-1 (tau - C qd - G) (+ damping), a fresh array."""
        if self._spring is not None or self._damping is not None:
            tau = tau.copy()
            if self._spring is not None:
                tau[self._s1] -= self._spring(float(q[self._s1]))
            if self._damping is not None:
                tau -= self._damping * v
        return pin.aba(self._model, self._data, q, v, tau)

    def rollout_heun2(self, q, v, seq, h: float):
        """:func:`heun_two_periods` over pairs of ``seq`` (even length), inlined: the
        hot loop of the default roll-out, about one model evaluation per period."""
        if self._damping is not None:
            for j in range(0, seq.shape[0], 2):
                q, v = heun_two_periods(self, q, v, seq[j], seq[j + 1], h)
            return q, v
        aba, model, data = pin.aba, self._model, self._data
        spring, s1 = self._spring, self._s1
        two_h, c1, c2 = 2.0 * h, 1.5 * h * h, 0.5 * h * h
        net = np.array(seq, dtype=float)  # torques less the spring, filled in as we go
        rows = iter(net)
        for ta, tb in zip(rows, rows):
            if spring is not None:
                ta[s1] -= spring(float(q[s1]))
            a1 = aba(model, data, q, v, ta)
            qe = q + two_h * v
            if spring is not None:
                tb[s1] -= spring(float(qe[s1]))
            a2 = aba(model, data, qe, v + two_h * a1, tb)
            q = qe + c1 * a1 + c2 * a2
            v = v + h * (a1 + a2)
        return q, v


def integrate_period(model: ArmModel, q, v, tau, h: float, substeps: int, method: str):
    """(q, v) after ``substeps`` steps of ``method`` of size h / substeps, tau held."""
    dt = h / substeps
    acc = model.accel
    if method == "symplectic_euler":
        for _ in range(substeps):
            v = v + dt * acc(q, v, tau)
            q = q + dt * v
    elif method == "euler":
        for _ in range(substeps):
            a = acc(q, v, tau)
            q = q + dt * v
            v = v + dt * a
    elif method == "heun":
        half = 0.5 * dt
        for _ in range(substeps):
            a1 = acc(q, v, tau)
            v1 = v + dt * a1
            a2 = acc(q + dt * v, v1, tau)
            q = q + half * (v + v1)
            v = v + half * (a1 + a2)
    elif method == "midpoint":
        half = 0.5 * dt
        for _ in range(substeps):
            a1 = acc(q, v, tau)
            vm = v + half * a1
            a2 = acc(q + half * v, vm, tau)
            q = q + dt * vm
            v = v + dt * a2
    elif method == "rk4":
        half, sixth = 0.5 * dt, dt / 6.0
        for _ in range(substeps):
            k1v = acc(q, v, tau)
            v2 = v + half * k1v
            k2v = acc(q + half * v, v2, tau)
            v3 = v + half * k2v
            k3v = acc(q + half * v2, v3, tau)
            v4 = v + dt * k3v
            k4v = acc(q + dt * v3, v4, tau)
            q = q + sixth * (v + 2.0 * (v2 + v3) + v4)
            v = v + sixth * (k1v + 2.0 * (k2v + k3v) + k4v)
    elif method == "heun2":
        raise ArmlabInputError("heun2 spans two periods: it is a roll-out method only")
    else:
        raise ArmlabInputError(f"unknown integration method {method!r}; choose from {METHODS}")
    return q, v


def heun_two_periods(model: ArmModel, q, v, tau_a, tau_b, h: float):
    """One two-stage step over two periods, each stage with the torque held in its
    own period (a ZOH-aware explicit trapezoid):

        a1 = a(q, v, tau_a),  a2 = a(q + 2h v, v + 2h a1, tau_b),
        v+ = v + h (a1 + a2),  q+ = q + 2h v + h^2 (1.5 a1 + 0.5 a2).

    The exact solution is v + h (A_a + A_b) + O(h^2) and
    q + 2h v + h^2 (1.5 A_a + 0.5 A_b) + O(h^3) (tau_a acts on q for longer), with A
    the accelerations at the start under each torque: the position update is exact to
    third order and the velocity update to O(h^3) + O(h^2 |dv a| |A_b - A_a|), so the
    scheme is second order and stays so when the torques jump (noise), at half the
    model evaluations of Heun per period.
    """
    a1 = model.accel(q, v, tau_a)
    two_h = 2.0 * h
    a2 = model.accel(q + two_h * v, v + two_h * a1, tau_b)
    hh = h * h
    return q + two_h * v + (1.5 * hh) * a1 + (0.5 * hh) * a2, v + h * (a1 + a2)


def _check_method(method: str) -> str:
    if method not in METHODS:
        raise ArmlabInputError(f"unknown integration method {method!r}; choose from "
                               f"{', '.join(METHODS)}")
    return method


def _check_backend(backend: str) -> str:
    if backend not in BACKENDS:
        raise ArmlabInputError(f"unknown predictor backend {backend!r}; choose from "
                               f"{', '.join(BACKENDS)}")
    return backend


def _warm_up(predictor) -> None:
    """One step on a scratch state, so that loading the compiled kernel (about 0.5 s for
    Numba's start-up in a fresh process; compiling it, once per install, about 15 s)
    happens when the predictor is built, not inside the first control step of a run."""
    n = predictor.n
    x = np.zeros(2 * n)
    predictor.step(predictor.initial_state(x, np.zeros(n)), x, np.zeros(n))
    predictor.evaluations = 0


def _f64(a) -> np.ndarray:
    """``a`` as a writable, C-contiguous float64 array (no copy when it already is):
    one array type for the kernels, so one compiled specialization."""
    if type(a) is np.ndarray and a.dtype == np.float64 and a.flags.c_contiguous \
            and a.flags.writeable:
        return a
    return np.array(a, dtype=float)


class RolloutPredictor:
    """Forward roll-out of the model from X(t_k) over the N inputs already sent.

    State layout: the ring of the last N sent torques, oldest first, (N * n,).

    Args:
        dyn: the predictor's model (ArmDynamics).
        period: Ts, s.
        steps: N = D / Ts (the delay the predictor assumes, in periods).
        substeps: integration steps per period.
        method: one of :data:`METHODS`.
        backend: ``"compiled"`` (one Numba call per step) or ``"python"`` (the
            reference); module docstring.

    ``evaluations`` counts the model evaluations of the last step (compiled backend).
    """

    name = "rollout"

    def __init__(self, dyn, period: float, steps: int, substeps: int = DEFAULT_ROLLOUT_SUBSTEPS,
                 method: str = DEFAULT_ROLLOUT_METHOD, backend: str = DEFAULT_BACKEND):
        self.model = ArmModel(dyn)
        self.period = positive_float("period", period)
        self.steps = positive_int("predictor steps", steps)
        self.substeps = positive_int("substeps", substeps)
        self.method = _check_method(method)
        self.backend = _check_backend(backend)
        self.n = self.model.n
        self.evaluations = 0
        if self.backend == "compiled":
            from armlab.controllers.predictor_kernels import METHOD_CODES, KernelModel

            self._kernel = KernelModel(dyn)
            self._code = METHOD_CODES[self.method]
            _warm_up(self)

    def describe(self) -> dict:
        return {"predictor": self.name, "method": self.method, "substeps": self.substeps,
                "assumed_delay_steps": self.steps, "period_s": self.period,
                "backend": self.backend}

    def initial_state(self, x0, u_init) -> np.ndarray:
        """The line before t = 0 holds ``u_init`` in every slot."""
        return np.tile(np.asarray(u_init, float), self.steps)

    def inputs(self, s) -> np.ndarray:
        return s.reshape(self.steps, self.n)

    def step(self, s, x, u_last) -> np.ndarray:
        """Push the torque sent last period, then roll out N periods from x.
        ``s`` (a float64 vector, as :meth:`initial_state` makes it) is updated in place."""
        n = self.n
        if self.backend == "compiled":
            from armlab.controllers.predictor_kernels import rollout_step_kernel

            if not (type(s) is np.ndarray and s.dtype == np.float64 and s.flags.c_contiguous
                    and s.flags.writeable and s.shape == (self.steps * n,)):
                raise ArmlabInputError(f"the predictor state must be a writable float64 "
                                       f"vector of {self.steps * n}, got {type(s).__name__} "
                                       f"{getattr(s, 'shape', '')}")
            k = self._kernel
            out = np.empty(2 * n)
            self.evaluations = rollout_step_kernel(k.chain, k.extra, self._code, s, _f64(x),
                                                   _f64(u_last), self.period, self.substeps,
                                                   out)
            return out
        s[:-n] = s[n:]
        s[-n:] = u_last
        return self.predict(x, s.reshape(self.steps, n))

    def predict(self, x, inputs) -> np.ndarray:
        """X after the input sequence (N, n), each held for one period, from x."""
        n = self.n
        if self.backend == "compiled":
            from armlab.controllers.predictor_kernels import rollout_kernel

            k = self._kernel
            out = np.empty(2 * n)
            inputs = np.ascontiguousarray(inputs, dtype=float)
            if inputs.ndim != 2 or inputs.shape[1] != n:
                raise ArmlabInputError(f"inputs must have shape (N, {n}), got {inputs.shape}")
            self.evaluations = rollout_kernel(k.chain, k.extra, self._code, _f64(x),
                                              _f64(inputs), self.period, self.substeps, out)
            return out
        q, v = x[:n].copy(), x[n:].copy()
        h, m, sub, meth = self.period, self.model, self.substeps, self.method
        if meth == "heun2":
            dt = h / sub
            # each period split into ``sub`` sub-periods with the same torque; pairs of
            # sub-periods make one step
            seq = np.repeat(inputs, sub, axis=0) if sub > 1 else inputs
            even = seq.shape[0] - seq.shape[0] % 2
            q, v = m.rollout_heun2(q, v, seq[:even], dt)
            if even < seq.shape[0]:
                q, v = integrate_period(m, q, v, seq[-1], dt, 1, "heun")
            return np.concatenate([q, v])
        for tau in inputs:
            q, v = integrate_period(m, q, v, tau, h, sub, meth)
        return np.concatenate([q, v])


class IntegralPredictor:
    """(3.8) evaluated recursively over a sliding window of N increments, O(1) a step.

    Feeding its own past predictions back makes the recursion numerically unstable:
    its quadrature error grows even with a perfect model (README, "Findings";
    ``tests/diagrams/test_delay.py``), as is known for distributed-delay control laws
    implemented by quadrature. ``resync = K > 0`` re-anchors the window every K steps:
    the N increments are recomputed along a roll-out of the model from the measured
    X(t_k) through the recorded inputs (the same quadrature), which resets the
    accumulated error; K = N costs one roll-out per window, O(1) amortized. The
    default, 0, is (3.8) as printed.

    State layout: [increments ring (N * 2n), inputs ring (N * n), running sum (2n),
    last prediction (2n), ring head (1), steps since the last exact re-summation (1),
    steps since the last re-anchoring (1)].

    Args:
        dyn: the predictor's model (ArmDynamics).
        period: Ts, s.
        steps: N = D / Ts.
        method: one-period quadrature of f along P(theta) (one of :data:`METHODS`).
        substeps: steps of ``method`` per period (default 1).
        resync: re-anchor every ``resync`` steps (0: never).
        backend: ``"compiled"`` (one Numba call per step) or ``"python"`` (the
            reference); module docstring.

    ``evaluations`` counts the model evaluations of the last step (compiled backend).
    """

    name = "integral"

    def __init__(self, dyn, period: float, steps: int, method: str = DEFAULT_INTEGRAL_METHOD,
                 substeps: int = 1, resync: int = 0, backend: str = DEFAULT_BACKEND):
        self.model = ArmModel(dyn)
        self.period = positive_float("period", period)
        self.steps = positive_int("predictor steps", steps)
        self.substeps = positive_int("substeps", substeps)
        self.method = _check_method(method)
        if self.method == "heun2":
            raise ArmlabInputError("heun2 spans two periods: it is a roll-out method only")
        if isinstance(resync, bool) or not isinstance(resync, (int, np.integer)) or resync < 0:
            raise ArmlabInputError(f"resync must be an integer >= 0 steps, got {resync!r}")
        self.resync = int(resync)
        self.backend = _check_backend(backend)
        self.n = self.model.n
        self.evaluations = 0
        if self.backend == "compiled":
            from armlab.controllers.predictor_kernels import METHOD_CODES, KernelModel

            self._kernel = KernelModel(dyn)
            self._code = METHOD_CODES[self.method]
        m, n = 2 * self.n, self.n
        N = self.steps
        self._ring = slice(0, N * m)
        self._inputs = slice(N * m, N * (m + n))
        base = N * (m + n)
        self._sum = slice(base, base + m)
        self._last = slice(base + m, base + 2 * m)
        self._head = base + 2 * m
        self._age = self._head + 1
        self._since = self._head + 2
        self.size = self._head + 3
        if self.backend == "compiled":
            _warm_up(self)

    def describe(self) -> dict:
        return {"predictor": self.name, "method": self.method, "substeps": self.substeps,
                "assumed_delay_steps": self.steps, "period_s": self.period,
                "resync_steps": self.resync, "backend": self.backend}

    def _increment(self, p, tau) -> np.ndarray:
        n = self.n
        if self.backend == "compiled":
            from armlab.controllers.predictor_kernels import period_kernel

            k = self._kernel
            q, v = np.array(p[:n], dtype=float), np.array(p[n:], dtype=float)
            period_kernel(k.chain, k.extra, self._code, q, v, _f64(tau), self.period,
                          self.substeps)
        else:
            q, v = integrate_period(self.model, p[:n], p[n:], tau, self.period, self.substeps,
                                    self.method)
        return np.concatenate([q - p[:n], v - p[n:]])

    def initial_state(self, x0, u_init) -> np.ndarray:
        """(3.9): P(theta) on [-D, 0] rolled out from P(-D) = X(0) through the initial
        contents of the line, ``u_init``.

        The window is left one increment short (I_{-N} ... I_{-2}, behind a zero slot
        that the first step drops), with P(-Ts) as the last prediction: the first step
        then adds I_{-1} under the torque the controller holds before t = 0 like any
        other step, and P(0) = X(0) + I_{-N} + ... + I_{-1}.
        """
        x0 = np.asarray(x0, float)
        u_init = np.asarray(u_init, float)
        m, N = 2 * self.n, self.steps
        s = np.zeros(self.size)
        ring = s[self._ring].reshape(N, m)
        s[self._inputs] = np.tile(u_init, N)
        p = x0.copy()
        for j in range(1, N):
            ring[j] = self._increment(p, u_init)
            p = p + ring[j]
        s[self._sum] = ring.sum(axis=0)
        s[self._last] = x0 + s[self._sum]
        s[self._head] = 0.0
        s[self._age] = 0.0
        return s

    def step(self, s, x, u_last) -> np.ndarray:
        """Add the increment from the last prediction under U_{k-1}; drop the oldest.
        ``s`` (a float64 vector, as :meth:`initial_state` makes it) is updated in place."""
        m, N, n = 2 * self.n, self.steps, self.n
        if self.backend == "compiled":
            from armlab.controllers.predictor_kernels import integral_step_kernel

            if not (type(s) is np.ndarray and s.dtype == np.float64 and s.flags.c_contiguous
                    and s.flags.writeable and s.shape == (self.size,)):
                raise ArmlabInputError(f"the predictor state must be a writable float64 "
                                       f"vector of {self.size}, got {type(s).__name__} "
                                       f"{getattr(s, 'shape', '')}")
            k = self._kernel
            out = np.empty(m)
            self.evaluations = integral_step_kernel(k.chain, k.extra, self._code, s, _f64(x),
                                                    _f64(u_last), self.period, self.substeps,
                                                    N, self.resync, out)
            return out
        ring = s[self._ring].reshape(N, m)
        inputs = s[self._inputs].reshape(N, n)
        head = int(s[self._head])
        new = self._increment(s[self._last], u_last)
        total = s[self._sum]
        total += new - ring[head]
        ring[head] = new
        inputs[head] = u_last
        head = (head + 1) % N
        s[self._head] = head
        s[self._age] += 1
        s[self._since] += 1
        if self.resync and s[self._since] >= self.resync:
            self._reanchor(x, ring, inputs, head, total)
            s[self._since] = 0.0
            s[self._age] = 0.0
        elif s[self._age] >= N:  # re-sum once a window: no round-off drift, O(1) amortized
            total[:] = ring.sum(axis=0)
            s[self._age] = 0.0
        p = x + total
        s[self._last] = p
        return p

    def _reanchor(self, x, ring, inputs, head, total) -> None:
        """Recompute the window along a roll-out from the measured state."""
        N, n = self.steps, self.n
        q, v = x[:n].copy(), x[n:].copy()
        for i in range(N):
            j = (head + i) % N  # oldest first
            q1, v1 = integrate_period(self.model, q, v, inputs[j], self.period,
                                      self.substeps, self.method)
            ring[j, :n] = q1 - q
            ring[j, n:] = v1 - v
            q, v = q1, v1
        total[:] = ring.sum(axis=0)


def make_predictor(name: str, dyn, period: float, steps: int, method: str | None = None,
                   substeps: int | None = None, resync: int = 0,
                   backend: str = DEFAULT_BACKEND):
    """A predictor by name (:data:`PREDICTORS`); ``"none"`` gives None. ``resync``
    applies to the integral scheme only; ``backend`` is ``"compiled"`` or ``"python"``."""
    if name not in PREDICTORS:
        raise ArmlabInputError(f"unknown predictor {name!r}; choose from {', '.join(PREDICTORS)}")
    if name == "none":
        return None
    if name == "rollout":
        return RolloutPredictor(dyn, period, steps,
                                substeps=substeps or DEFAULT_ROLLOUT_SUBSTEPS,
                                method=method or DEFAULT_ROLLOUT_METHOD, backend=backend)
    return IntegralPredictor(dyn, period, steps, method=method or DEFAULT_INTEGRAL_METHOD,
                             substeps=substeps or 1, resync=resync, backend=backend)
