"""Compiled predictor steps: the roll-out and the integral recursion as one Numba call each.

Profiled (``armlab bench predictor``; cProfile): the Python roll-out spends about half
of each step in binding and NumPy overhead around ~100 ``pinocchio.aba`` calls on
7-vectors. Here the whole step runs compiled: the push of the last sent torque into
the held-input buffer, the integral's window of increments, and, from
:mod:`armlab.models.kernels`, f(X, U) of (3.1) (:mod:`~armlab.models.kernels.arm_model`)
and the integrators (:mod:`~armlab.models.kernels.integrators`). Each step repeats,
operation for operation, the NumPy expressions of :mod:`armlab.controllers.predictor`
(``backend = "python"``), so the two differ only by the round-off of the ABA itself
(tests: <= 1e-12 relative on recorded buffers).
"""

from __future__ import annotations

import numpy as np

from armlab.models.kernels.arm_model import workspace
from armlab.models.kernels.integrators import integrate_period_into, rollout_into
from armlab.models.numba_cache import njit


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
