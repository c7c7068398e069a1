"""Compiled predictor steps: the roll-out and the integral recursion as one Numba call each.

Profiled (``armlab bench predictor``; cProfile): the Python roll-out spends about half
of each step in binding and NumPy overhead around ~100 ``pinocchio.aba`` calls on
7-vectors. Here the whole step runs compiled: the push of the last sent torque into
the held-input buffer, the S1 spring term and damping of f(X, U) (3.1), the forward
dynamics (:func:`armlab.models.compiled_aba.aba_into`) and the integration loop.
Each scheme repeats, operation for operation, the NumPy expressions of
:mod:`armlab.controllers.predictor` (which stays as the reference, ``backend =
"python"``), so the two differ only by the round-off of the ABA itself (tests:
<= 1e-12 relative on recorded buffers).

Method codes (:data:`METHOD_CODES`) select the scheme inside the kernels.
"""

from __future__ import annotations

import numpy as np
from armlab.models.numba_cache import njit

from armlab.models.compiled import ChainConstants, spring_torque, spring_vector
from armlab.models.compiled_aba import aba_into, aba_workspace, chain_tuple

METHOD_CODES = {"euler": 0, "symplectic_euler": 1, "heun": 2, "midpoint": 3, "rk4": 4,
                "heun2": 5}
_EULER, _SYMPLECTIC, _HEUN, _MIDPOINT, _RK4, _HEUN2 = range(6)


class KernelModel:
    """f(X, U) of (3.1) as the kernels take it: the chain's constants, the S1 spring
    and the damping, read from an :class:`armlab.models.dynamics.ArmDynamics` (the
    predictor's model, exact or perturbed) at construction."""

    def __init__(self, dyn):
        n = dyn.n
        self.n = n
        self.chain = chain_tuple(ChainConstants.from_model(dyn.model, "the compiled predictor"))
        self.spring = spring_vector(dyn.spring)
        self.s1 = dyn.spring_indices[0] if dyn.spring_indices else 0
        damping = np.asarray(dyn.damping, float) if dyn.options.damping else np.zeros(n)
        self.damping = np.ascontiguousarray(damping)
        # (spring vector, s1, damping, damping on): the "extra" tuple of the kernels
        self.extra = (self.spring, self.s1, self.damping, bool(dyn.options.damping))

    def accel(self, q, v, tau) -> np.ndarray:
        out = np.empty(self.n)
        _accel_kernel(self.chain, self.extra, np.ascontiguousarray(q, dtype=float),
                      np.ascontiguousarray(v, dtype=float),
                      np.ascontiguousarray(tau, dtype=float), out)
        return out


@njit(cache=True)
def workspace(n):
    """Everything a step needs besides its inputs: the ABA's work arrays and vectors."""
    return aba_workspace(n), np.empty((16, n))


@njit(cache=True)
def accel_into(chain, extra, q, v, tau, out, ws):
    """out = M^-1 (tau - S1 spring - D v - C v - G_links): f's velocity part.
    The same operations as ``ArmModel.accel`` (spring first, then damping)."""
    spring, s1, damping, has_damping = extra
    aws, vec = ws
    net = vec[15]
    for i in range(q.shape[0]):
        net[i] = tau[i]
    if spring[5] > 0.0:
        net[s1] -= spring_torque(spring, q[s1])
    if has_damping:
        for i in range(q.shape[0]):
            net[i] -= damping[i] * v[i]
    aba_into(chain, q, v, net, out, aws)


@njit(cache=True)
def _accel_kernel(chain, extra, q, v, tau, out):
    accel_into(chain, extra, q, v, tau, out, workspace(q.shape[0]))


@njit(cache=True)
def integrate_period_into(chain, extra, method, q, v, tau, h, substeps, ws):
    """(q, v) <- after ``substeps`` steps of ``method`` of size h / substeps, tau held
    (``integrate_period`` of :mod:`armlab.controllers.predictor`, the same operations).
    Returns the number of model evaluations.

    Written as a loop over stages with one model-evaluation site (compiled once, not
    once per method and stage); stage s > 0 starts from
    (q + c_s w_{s-1}, v + c_s a_{s-1}), w_0 = v, w_1 = v2, w_2 = v3.
    """
    n = q.shape[0]
    vec = ws[1]
    a1, a2, a3, a4, qt, v2, v3, v4 = vec[0], vec[1], vec[2], vec[3], vec[4], vec[5], vec[6], \
        vec[7]
    dt = h / substeps
    half = 0.5 * dt
    sixth = dt / 6.0
    if method == _EULER or method == _SYMPLECTIC:
        stages = 1
    elif method == _RK4:
        stages = 4
    else:
        stages = 2
    for _ in range(substeps):
        for st in range(stages):
            if st == 0:
                accel_into(chain, extra, q, v, tau, a1, ws)
                continue
            c = dt if (method == _HEUN or st == 3) else half
            a_prev = vec[st - 1]
            w_prev = v if st == 1 else vec[3 + st]
            vs = vec[4 + st]
            for i in range(n):
                vs[i] = v[i] + c * a_prev[i]
                qt[i] = q[i] + c * w_prev[i]
            accel_into(chain, extra, qt, vs, tau, vec[st], ws)
        if method == _SYMPLECTIC:
            for i in range(n):
                v[i] = v[i] + dt * a1[i]
                q[i] = q[i] + dt * v[i]
        elif method == _EULER:
            for i in range(n):
                q[i] = q[i] + dt * v[i]
                v[i] = v[i] + dt * a1[i]
        elif method == _HEUN:
            for i in range(n):
                q[i] = q[i] + half * (v[i] + v2[i])
                v[i] = v[i] + half * (a1[i] + a2[i])
        elif method == _MIDPOINT:
            for i in range(n):
                q[i] = q[i] + dt * v2[i]
                v[i] = v[i] + dt * a2[i]
        else:  # _RK4
            for i in range(n):
                q[i] = q[i] + sixth * (v[i] + 2.0 * (v2[i] + v3[i]) + v4[i])
                v[i] = v[i] + sixth * (a1[i] + 2.0 * (a2[i] + a3[i]) + a4[i])
    return stages * substeps


@njit(cache=True)
def _heun2_pair(chain, extra, q, v, ta, tb, h, ws):
    """``ArmModel.rollout_heun2``'s step over two periods (torques ta, tb), in place."""
    n = q.shape[0]
    vec = ws[1]
    a1, a2, qe, ve = vec[0], vec[1], vec[4], vec[5]
    two_h, c1, c2 = 2.0 * h, 1.5 * h * h, 0.5 * h * h
    accel_into(chain, extra, q, v, ta, a1, ws)
    for i in range(n):
        qe[i] = q[i] + two_h * v[i]
        ve[i] = v[i] + two_h * a1[i]
    accel_into(chain, extra, qe, ve, tb, a2, ws)
    for i in range(n):
        q[i] = qe[i] + c1 * a1[i] + c2 * a2[i]
        v[i] = v[i] + h * (a1[i] + a2[i])


@njit(cache=True)
def rollout_into(chain, extra, method, x, inputs, h, substeps, out, ws):
    """``RolloutPredictor.predict``: X after ``inputs`` (N, n), each held one period,
    from x (2n,), into out (2n,). Returns the number of model evaluations."""
    N, n = inputs.shape
    q, v = out[:n], out[n:]
    for i in range(n):
        q[i] = x[i]
        v[i] = x[n + i]
    evals = 0
    meth, k0, sub, hk = method, 0, substeps, h
    if method == _HEUN2:
        dt = h / substeps
        # the period sequence repeated ``substeps`` times; pairs of sub-periods make a step
        total = N * substeps
        even = total - total % 2
        for j in range(0, even, 2):
            _heun2_pair(chain, extra, q, v, inputs[j // substeps], inputs[(j + 1) // substeps],
                        dt, ws)
            evals += 2
        # an odd sub-period left: one Heun step under the last torque
        meth, k0, sub, hk = _HEUN, N - 1 if even < total else N, 1, dt
    for k in range(k0, N):
        evals += integrate_period_into(chain, extra, meth, q, v, inputs[k], hk, sub, ws)
    return evals


@njit(cache=True)
def rollout_kernel(chain, extra, method, x, inputs, h, substeps, out):
    return rollout_into(chain, extra, method, x, inputs, h, substeps, out,
                        workspace(x.shape[0] // 2))


@njit(cache=True)
def rollout_step_kernel(chain, extra, method, s, x, u_last, h, substeps, out):
    """``RolloutPredictor.step``: push u_last into the buffer s (N * n, oldest first),
    then roll out from x. Returns the number of model evaluations."""
    n = u_last.shape[0]
    size = s.shape[0]
    for k in range(size - n):
        s[k] = s[k + n]
    for i in range(n):
        s[size - n + i] = u_last[i]
    return rollout_into(chain, extra, method, x, s.reshape((size // n, n)), h, substeps, out,
                        workspace(n))


@njit(cache=True)
def period_kernel(chain, extra, method, q, v, tau, h, substeps):
    """One ``integrate_period`` in place on q, v. Returns the model evaluations."""
    return integrate_period_into(chain, extra, method, q, v, tau, h, substeps,
                                 workspace(q.shape[0]))


@njit(cache=True)
def _increment_into(chain, extra, method, p, tau, h, substeps, inc, ws):
    """inc = (integrate_period from p under tau) - p; returns the model evaluations."""
    m = p.shape[0]
    n = m // 2
    vec = ws[1]
    q, v = vec[8], vec[9]
    for i in range(n):
        q[i] = p[i]
        v[i] = p[n + i]
    evals = integrate_period_into(chain, extra, method, q, v, tau, h, substeps, ws)
    for i in range(n):
        inc[i] = q[i] - p[i]
        inc[n + i] = v[i] - p[n + i]
    return evals


@njit(cache=True)
def integral_step_kernel(chain, extra, method, s, x, u_last, h, substeps, N, resync, out):
    """``IntegralPredictor.step`` on its state s (layout in its docstring), P into out.
    Returns the number of model evaluations."""
    n = u_last.shape[0]
    m = 2 * n
    ws = workspace(n)
    ring = s[:N * m].reshape((N, m))
    inputs = s[N * m:N * (m + n)].reshape((N, n))
    base = N * (m + n)
    total = s[base:base + m]
    last = s[base + m:base + 2 * m]
    ih, ia, isn = base + 2 * m, base + 2 * m + 1, base + 2 * m + 2
    head = int(s[ih])
    new = np.empty(m)
    evals = _increment_into(chain, extra, method, last, u_last, h, substeps, new, ws)
    for i in range(m):
        total[i] += new[i] - ring[head, i]
        ring[head, i] = new[i]
    for i in range(n):
        inputs[head, i] = u_last[i]
    head = (head + 1) % N
    s[ih] = head
    s[ia] += 1.0
    s[isn] += 1.0
    resum = False
    if resync > 0 and s[isn] >= resync:
        # re-anchor: the window along a roll-out from the measured x, oldest input first
        vec = ws[1]
        q, v, q0, v0 = vec[10], vec[11], vec[12], vec[13]
        for i in range(n):
            q[i] = x[i]
            v[i] = x[n + i]
        for k in range(N):
            j = (head + k) % N
            for i in range(n):
                q0[i] = q[i]
                v0[i] = v[i]
            evals += integrate_period_into(chain, extra, method, q, v, inputs[j], h, substeps, ws)
            for i in range(n):
                ring[j, i] = q[i] - q0[i]
                ring[j, n + i] = v[i] - v0[i]
        resum = True
        s[isn] = 0.0
        s[ia] = 0.0
    elif s[ia] >= N:  # re-sum once a window: no round-off drift, O(1) amortized
        resum = True
        s[ia] = 0.0
    if resum:
        for i in range(m):
            total[i] = ring[0, i]
        for k in range(1, N):
            for i in range(m):
                total[i] += ring[k, i]
    for i in range(m):
        out[i] = x[i] + total[i]
        last[i] = out[i]
    return evals
