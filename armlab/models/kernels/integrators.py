"""The integrators of the predictors (3.8)/(3.11), compiled: every method of
:data:`METHODS` over held torques, on f(X, U) of (3.1).

Each repeats, operation for operation, its reference in
:mod:`armlab.models.kernels.reference` (``integrate_period``, ``heun_two_periods``,
``rollout``), so the two differ only by the round-off of the ABA itself
(tests/models/kernels/test_integrators.py). Method codes (:data:`METHOD_CODES`)
select the scheme inside the kernels. The workspace is
:func:`armlab.models.kernels.arm_model.workspace` (rows 0-7 are the stages').
"""

from __future__ import annotations

from armlab.models.kernels.arm_model import accel_into, workspace
from armlab.models.kernels.reference import METHODS
from armlab.models.numba_cache import njit

#: The kernels' code of each method of :data:`METHODS`.
METHOD_CODES = {name: code for code, name in enumerate(METHODS)}
_EULER, _SYMPLECTIC, _HEUN, _MIDPOINT, _RK4, _HEUN2 = range(6)


@njit(cache=True)
def integrate_period_into(chain, extra, method, q, v, tau, h, substeps, ws):
    """(q, v) <- after ``substeps`` steps of ``method`` of size h / substeps, tau held
    (:func:`~armlab.models.kernels.reference.integrate_period`, the same operations).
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
def heun_two_periods_into(chain, extra, q, v, ta, tb, h, ws):
    """:func:`~armlab.models.kernels.reference.heun_two_periods` in place: one step over
    two periods under torques ta, tb (the step of ``ArmModel.rollout_heun2``)."""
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
    """X after ``inputs`` (N, n), each held one period, from x (2n,), into out (2n,)
    (:func:`~armlab.models.kernels.reference.rollout`). Returns the number of model
    evaluations."""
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
            heun_two_periods_into(chain, extra, q, v, inputs[j // substeps],
                                  inputs[(j + 1) // substeps], dt, ws)
            evals += 2
        # an odd sub-period left: one Heun step under the last torque
        meth, k0, sub, hk = _HEUN, N - 1 if even < total else N, 1, dt
    for k in range(k0, N):
        evals += integrate_period_into(chain, extra, meth, q, v, inputs[k], hk, sub, ws)
    return evals


@njit(cache=True)
def rollout_kernel(chain, extra, method, x, inputs, h, substeps, out):
    """:func:`rollout_into` with its own workspace (one call from Python)."""
    return rollout_into(chain, extra, method, x, inputs, h, substeps, out,
                        workspace(x.shape[0] // 2))


@njit(cache=True)
def period_kernel(chain, extra, method, q, v, tau, h, substeps):
    """:func:`integrate_period_into` in place on q, v, with its own workspace.
    Returns the model evaluations."""
    return integrate_period_into(chain, extra, method, q, v, tau, h, substeps,
                                 workspace(q.shape[0]))
