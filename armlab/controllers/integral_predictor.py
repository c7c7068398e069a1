"""The integral predictor (3.8) evaluated recursively, O(1) a step
(:class:`IntegralPredictor`; the scheme, its initial window (3.9) and ``resync``:
:mod:`armlab.controllers.predictor`), with its two backends: :class:`ReferenceIntegral`
(NumPy around Pinocchio) and :class:`CompiledIntegral` (one Numba call per step).
"""

from __future__ import annotations

import numpy as np

from armlab.controllers.predictor_backend import (
    DEFAULT_BACKEND,
    DEFAULT_INTEGRAL_METHOD,
    _ByBackend,
    _check_state,
    _Compiled,
    _f64,
    _settings,
)
from armlab.controllers.predictor_kernels import integral_step_kernel
from armlab.errors import ArmlabInputError
from armlab.models.kernels.integrators import period_kernel
from armlab.models.kernels.reference import integrate_period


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
        _settings(self, dyn, period, steps, substeps, method)
        if self.method == "heun2":
            raise ArmlabInputError("heun2 spans two periods: it is a roll-out method only")
        if isinstance(resync, bool) or not isinstance(resync, (int, np.integer)) or resync < 0:
            raise ArmlabInputError(f"resync must be an integer >= 0 steps, got {resync!r}")
        self.resync = int(resync)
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


_ByBackend.BACKEND_CLASSES[IntegralPredictor] = {"compiled": CompiledIntegral,
                                                 "python": ReferenceIntegral}
