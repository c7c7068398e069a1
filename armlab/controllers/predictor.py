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
exact or perturbed), each with two backends, one class per backend behind the
scheme's interface (``initial_state``, ``step``, ``predict``, ``describe``; the
scheme's constructor with ``backend=`` gives the class of that backend):

* ``"compiled"`` (default; :class:`CompiledRollout`, :class:`CompiledIntegral`): one
  predictor step is one Numba call
  (:mod:`armlab.controllers.predictor_kernels`: buffer push and window, around the
  compiled f(X, U) and integrators of :mod:`armlab.models.kernels`); about 2 us per
  model evaluation.
* ``"python"`` (:class:`ReferenceRollout`, :class:`ReferenceIntegral`): the reference
  (:mod:`armlab.models.kernels.reference`: NumPy around
  Pinocchio's ABA with the S1 spring added as a scalar): about 5 us per model
  evaluation. The compiled kernels repeat its operations one for one; the two agree
  to the ABA's round-off (tests).

State lives in the Drake context (the discrete state of
:class:`armlab.controllers.predictor_system.PredictorSystem`), as a flat vector whose
layout each scheme defines; ``step(s, x, u_last)`` updates it in place and returns P.
"""

from __future__ import annotations

import numpy as np

from armlab.controllers.predictor_kernels import (
    integral_step_kernel,
    rollout_step_kernel,
)
from armlab.errors import ArmlabInputError
from armlab.models.kernels.arm_model import KernelModel
from armlab.models.kernels.integrators import (
    METHOD_CODES,
    period_kernel,
    rollout_kernel,
)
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


def _check_state(s, size: int) -> None:
    if not (type(s) is np.ndarray and s.dtype == np.float64 and s.flags.c_contiguous
            and s.flags.writeable and s.shape == (size,)):
        raise ArmlabInputError(f"the predictor state must be a writable float64 vector of "
                               f"{size}, got {type(s).__name__} {getattr(s, 'shape', '')}")


class _ByBackend:
    """``Scheme(..., backend=b)`` constructs the scheme's class for backend ``b``."""

    BACKEND_CLASSES: dict = {}

    def __new__(cls, *args, backend: str = DEFAULT_BACKEND, **kwargs):
        if cls in _ByBackend.BACKEND_CLASSES:
            cls = _ByBackend.BACKEND_CLASSES[cls][_check_backend(backend)]
        return super().__new__(cls)


class RolloutPredictor(_ByBackend):
    """Forward roll-out of the model from X(t_k) over the N inputs already sent.

    State layout: the ring of the last N sent torques, oldest first, (N * n,).

    Args:
        dyn: the predictor's model (ArmDynamics).
        period: Ts, s.
        steps: N = D / Ts (the delay the predictor assumes, in periods).
        substeps: integration steps per period.
        method: one of :data:`METHODS`.
        backend: ``"compiled"`` (:class:`CompiledRollout`) or ``"python"``
            (:class:`ReferenceRollout`).

    ``evaluations`` counts the model evaluations of the last step (compiled backend).
    """

    name = "rollout"
    backend = ""

    def __init__(self, dyn, period: float, steps: int, substeps: int = DEFAULT_ROLLOUT_SUBSTEPS,
                 method: str = DEFAULT_ROLLOUT_METHOD, backend: str = DEFAULT_BACKEND):
        self.model = ArmModel(dyn)
        self.period = positive_float("period", period)
        self.steps = positive_int("predictor steps", steps)
        self.substeps = positive_int("substeps", substeps)
        self.method = _check_method(method)
        self.n = self.model.n
        self.evaluations = 0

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
        s[:-n] = s[n:]
        s[-n:] = u_last
        return self.predict(x, s.reshape(self.steps, n))

    def predict(self, x, inputs) -> np.ndarray:
        """X after the input sequence (N, n), each held for one period, from x."""
        raise NotImplementedError


class ReferenceRollout(RolloutPredictor):
    """:class:`RolloutPredictor` in NumPy around Pinocchio (the reference)."""

    backend = "python"

    def predict(self, x, inputs) -> np.ndarray:
        return rollout(self.model, x, inputs, self.period, self.substeps, self.method)


class _Compiled:
    """The compiled backend's set-up, shared by both schemes: f(X, U) read into the
    kernels' constants, the method's code, and the kernel loaded before the first step."""

    backend = "compiled"

    def __init__(self, dyn, *args, **kwargs):
        super().__init__(dyn, *args, **kwargs)
        self._kernel = KernelModel(dyn)
        self._code = METHOD_CODES[self.method]
        _warm_up(self)


class CompiledRollout(_Compiled, RolloutPredictor):
    """:class:`RolloutPredictor` as one Numba call per step (the same operations)."""

    def step(self, s, x, u_last) -> np.ndarray:
        _check_state(s, self.steps * self.n)
        k = self._kernel
        out = np.empty(2 * self.n)
        self.evaluations = rollout_step_kernel(k.chain, k.extra, self._code, s, _f64(x),
                                               _f64(u_last), self.period, self.substeps, out)
        return out

    def predict(self, x, inputs) -> np.ndarray:
        n, k = self.n, self._kernel
        inputs = np.ascontiguousarray(inputs, dtype=float)
        if inputs.ndim != 2 or inputs.shape[1] != n:
            raise ArmlabInputError(f"inputs must have shape (N, {n}), got {inputs.shape}")
        out = np.empty(2 * n)
        self.evaluations = rollout_kernel(k.chain, k.extra, self._code, _f64(x), _f64(inputs),
                                          self.period, self.substeps, out)
        return out


class IntegralPredictor(_ByBackend):
    """(3.8) evaluated recursively over a sliding window of N increments, O(1) a step.

    Feeding its own past predictions back makes the recursion numerically unstable:
    its quadrature error grows even with a perfect model (README, "Findings";
    ``tests/diagrams/test_delay.py``), as is known for distributed-delay control laws
    implemented by quadrature. ``resync = K > 0`` re-anchors the window every K steps:
    the N increments are recomputed along a roll-out of the model from the measured
    X(t_k) through the recorded inputs (the same quadrature), which resets the
    accumulated error; K = N costs one roll-out per window, O(1) amortized. The
    default, 0, is (3.8) as printed.

    State layout (:attr:`layout`): [increments ring (N * 2n), inputs ring (N * n),
    running sum (2n), last prediction (2n), ring head (1), steps since the last exact
    re-summation (1), steps since the last re-anchoring (1)].

    Args:
        dyn: the predictor's model (ArmDynamics).
        period: Ts, s.
        steps: N = D / Ts.
        method: one-period quadrature of f along P(theta) (one of :data:`METHODS`).
        substeps: steps of ``method`` per period (default 1).
        resync: re-anchor every ``resync`` steps (0: never).
        backend: ``"compiled"`` (:class:`CompiledIntegral`) or ``"python"``
            (:class:`ReferenceIntegral`).

    ``evaluations`` counts the model evaluations of the last step (compiled backend).
    """

    name = "integral"
    backend = ""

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
        self.n = self.model.n
        self.evaluations = 0
        m, n, N = 2 * self.n, self.n, self.steps
        base = N * (m + n)
        self.layout = {"ring": slice(0, N * m), "inputs": slice(N * m, base),
                       "sum": slice(base, base + m), "last": slice(base + m, base + 2 * m),
                       "head": base + 2 * m, "age": base + 2 * m + 1,
                       "since": base + 2 * m + 2}
        self.size = base + 2 * m + 3

    def describe(self) -> dict:
        return {"predictor": self.name, "method": self.method, "substeps": self.substeps,
                "assumed_delay_steps": self.steps, "period_s": self.period,
                "resync_steps": self.resync, "backend": self.backend}

    def increment(self, p, tau) -> np.ndarray:
        """One period of f from the state p under tau, as the change of the state."""
        raise NotImplementedError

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
        m, N, L = 2 * self.n, self.steps, self.layout
        s = np.zeros(self.size)
        ring = s[L["ring"]].reshape(N, m)
        s[L["inputs"]] = np.tile(u_init, N)
        p = x0.copy()
        for j in range(1, N):
            ring[j] = self.increment(p, u_init)
            p = p + ring[j]
        s[L["sum"]] = ring.sum(axis=0)
        s[L["last"]] = x0 + s[L["sum"]]
        s[L["head"]] = 0.0
        s[L["age"]] = 0.0
        return s


class ReferenceIntegral(IntegralPredictor):
    """:class:`IntegralPredictor` in NumPy around Pinocchio (the reference)."""

    backend = "python"

    def increment(self, p, tau) -> np.ndarray:
        n = self.n
        q, v = integrate_period(self.model, p[:n], p[n:], tau, self.period, self.substeps,
                                self.method)
        return np.concatenate([q - p[:n], v - p[n:]])

    def step(self, s, x, u_last) -> np.ndarray:
        """Add the increment from the last prediction under U_{k-1}; drop the oldest.
        ``s`` (a float64 vector, as :meth:`initial_state` makes it) is updated in place."""
        m, N, n, L = 2 * self.n, self.steps, self.n, self.layout
        ring = s[L["ring"]].reshape(N, m)
        inputs = s[L["inputs"]].reshape(N, n)
        head = int(s[L["head"]])
        new = self.increment(s[L["last"]], u_last)
        total = s[L["sum"]]
        total += new - ring[head]
        ring[head] = new
        inputs[head] = u_last
        head = (head + 1) % N
        s[L["head"]] = head
        s[L["age"]] += 1
        s[L["since"]] += 1
        if self.resync and s[L["since"]] >= self.resync:
            self._reanchor(x, ring, inputs, head, total)
            s[L["since"]] = 0.0
            s[L["age"]] = 0.0
        elif s[L["age"]] >= N:  # re-sum once a window: no round-off drift, O(1) amortized
            total[:] = ring.sum(axis=0)
            s[L["age"]] = 0.0
        p = x + total
        s[L["last"]] = p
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


class CompiledIntegral(_Compiled, IntegralPredictor):
    """:class:`IntegralPredictor` as one Numba call per step (the same operations)."""

    def increment(self, p, tau) -> np.ndarray:
        n, k = self.n, self._kernel
        q, v = np.array(p[:n], dtype=float), np.array(p[n:], dtype=float)
        period_kernel(k.chain, k.extra, self._code, q, v, _f64(tau), self.period,
                      self.substeps)
        return np.concatenate([q - p[:n], v - p[n:]])

    def step(self, s, x, u_last) -> np.ndarray:
        _check_state(s, self.size)
        k = self._kernel
        out = np.empty(2 * self.n)
        self.evaluations = integral_step_kernel(k.chain, k.extra, self._code, s, _f64(x),
                                                _f64(u_last), self.period, self.substeps,
                                                self.steps, self.resync, out)
        return out


_ByBackend.BACKEND_CLASSES = {
    RolloutPredictor: {"compiled": CompiledRollout, "python": ReferenceRollout},
    IntegralPredictor: {"compiled": CompiledIntegral, "python": ReferenceIntegral},
}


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
