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

from armlab.controllers.integral_predictor import (  # re-exported (__all__)
    CompiledIntegral,
    IntegralPredictor,
    ReferenceIntegral,
)
from armlab.controllers.predictor_backend import (  # re-exported (__all__)
    BACKENDS,
    DEFAULT_BACKEND,
    DEFAULT_INTEGRAL_METHOD,
    DEFAULT_ROLLOUT_METHOD,
    DEFAULT_ROLLOUT_SUBSTEPS,
    METHODS,
    PREDICTORS,
    _ByBackend,
    _check_state,
    _Compiled,
    _f64,
    _settings,
)
from armlab.controllers.predictor_kernels import rollout_step_kernel
from armlab.errors import ArmlabInputError
from armlab.models.kernels.integrators import rollout_kernel
from armlab.models.kernels.reference import rollout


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
        _settings(self, dyn, period, steps, substeps, method)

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


_ByBackend.BACKEND_CLASSES[RolloutPredictor] = {"compiled": CompiledRollout,
                                                "python": ReferenceRollout}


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


__all__ = ["BACKENDS", "DEFAULT_BACKEND", "DEFAULT_INTEGRAL_METHOD", "DEFAULT_ROLLOUT_METHOD",
           "DEFAULT_ROLLOUT_SUBSTEPS", "METHODS", "PREDICTORS", "CompiledIntegral",
           "CompiledRollout", "IntegralPredictor", "ReferenceIntegral", "ReferenceRollout",
           "RolloutPredictor", "make_predictor"]
