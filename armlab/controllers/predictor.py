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
  (:mod:`armlab.controllers.predictor_kernels`: buffer push and window, around the
  compiled f(X, U) and integrators of :mod:`armlab.models.kernels`); about 2 us per
  model evaluation.
* ``"python"``: the reference (:mod:`armlab.models.kernels.reference`: NumPy around
  Pinocchio's ABA with the S1 spring added as a scalar): about 5 us per model
  evaluation. The compiled kernels repeat its operations one for one; the two agree
  to the ABA's round-off (tests).

State lives in the Drake context (the controller's discrete state), as a flat vector
whose layout each predictor defines; ``step(s, x, u_last)`` updates it in place and
returns P.
"""

from __future__ import annotations

import numpy as np

from armlab.errors import ArmlabInputError
from armlab.models.kernels.reference import METHODS, ArmModel, integrate_period, rollout
from armlab.validation import positive_float, positive_int

PREDICTORS = ("none", "rollout", "integral")
BACKENDS = ("compiled", "python")
DEFAULT_BACKEND = "compiled"
#: Defaults chosen by the step-size study (README, ``armlab delay study``).
DEFAULT_ROLLOUT_METHOD = "heun2"
DEFAULT_ROLLOUT_SUBSTEPS = 1
DEFAULT_INTEGRAL_METHOD = "rk4"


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
            from armlab.models.kernels.arm_model import KernelModel
            from armlab.models.kernels.integrators import METHOD_CODES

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
            from armlab.models.kernels.integrators import rollout_kernel

            k = self._kernel
            out = np.empty(2 * n)
            inputs = np.ascontiguousarray(inputs, dtype=float)
            if inputs.ndim != 2 or inputs.shape[1] != n:
                raise ArmlabInputError(f"inputs must have shape (N, {n}), got {inputs.shape}")
            self.evaluations = rollout_kernel(k.chain, k.extra, self._code, _f64(x),
                                              _f64(inputs), self.period, self.substeps, out)
            return out
        return rollout(self.model, x, inputs, self.period, self.substeps, self.method)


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
            from armlab.models.kernels.arm_model import KernelModel
            from armlab.models.kernels.integrators import METHOD_CODES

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
            from armlab.models.kernels.integrators import period_kernel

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
