"""Compiled model steps of the arm behind an inertia-shaped local damping (issue 11).

The robot-side loop of :mod:`armlab.controllers.local_loop` can damp with
-c M_r(q) qd: every direction of motion then decays at the same rate c (M^-1 c M = c I
when the robot's model is right), which a diagonal damping cannot do on Baxter's
coupled inertia (its rates spread from 0.1 c to 3 c). The remote model of that loop is

    qdd = M_m^-1 (tau - b qd - S1 spring - C qd - G_m) - c qd,

i.e. the predictor kernels' f(X, U) (:func:`armlab.controllers.predictor_kernels.accel_into`,
any diagonal damping b, spring and gravity as the model has them) minus c qd. These
kernels repeat the roll-out (heun2, the default scheme) and the one-period RK4 step
of :mod:`armlab.controllers.predictor_kernels` with that acceleration; ``rate = 0``
gives the same numbers as those kernels (a test).
"""

from __future__ import annotations

from armlab.controllers.predictor_kernels import accel_into, workspace
from armlab.models.numba_cache import njit


@njit(cache=True)
def accel_rate_into(chain, extra, rate, q, v, tau, out, ws):
    """out = f(q, v, tau) - rate * v."""
    accel_into(chain, extra, q, v, tau, out, ws)
    if rate != 0.0:
        for i in range(q.shape[0]):
            out[i] -= rate * v[i]


@njit(cache=True)
def _heun_period(chain, extra, rate, q, v, tau, h, ws):
    """One Heun step of size h under tau, in place."""
    n = q.shape[0]
    vec = ws[1]
    a1, a2, qt, vt = vec[0], vec[1], vec[4], vec[5]
    accel_rate_into(chain, extra, rate, q, v, tau, a1, ws)
    for i in range(n):
        qt[i] = q[i] + h * v[i]
        vt[i] = v[i] + h * a1[i]
    accel_rate_into(chain, extra, rate, qt, vt, tau, a2, ws)
    for i in range(n):
        q[i] = q[i] + 0.5 * h * (v[i] + vt[i])
        v[i] = v[i] + 0.5 * h * (a1[i] + a2[i])


@njit(cache=True)
def rollout_rate_kernel(chain, extra, rate, x, inputs, h, substeps, out):
    """X after ``inputs`` (N, n), each held one period of h, from x, by heun2 over pairs
    of sub-periods (h / substeps) and one Heun step for an odd one left; into out.
    Returns the number of model evaluations."""
    N, n = inputs.shape
    ws = workspace(n)
    vec = ws[1]
    q, v = out[:n], out[n:]
    for i in range(n):
        q[i] = x[i]
        v[i] = x[n + i]
    a1, a2, qe, ve = vec[0], vec[1], vec[4], vec[5]
    dt = h / substeps
    two_h, c1, c2 = 2.0 * dt, 1.5 * dt * dt, 0.5 * dt * dt
    total = N * substeps
    even = total - total % 2
    evals = 0
    for j in range(0, even, 2):
        ta, tb = inputs[j // substeps], inputs[(j + 1) // substeps]
        accel_rate_into(chain, extra, rate, q, v, ta, a1, ws)
        for i in range(n):
            qe[i] = q[i] + two_h * v[i]
            ve[i] = v[i] + two_h * a1[i]
        accel_rate_into(chain, extra, rate, qe, ve, tb, a2, ws)
        for i in range(n):
            q[i] = qe[i] + c1 * a1[i] + c2 * a2[i]
            v[i] = v[i] + dt * (a1[i] + a2[i])
        evals += 2
    if even < total:
        _heun_period(chain, extra, rate, q, v, inputs[N - 1], dt, ws)
        evals += 2
    return evals


@njit(cache=True)
def period_rate_kernel(chain, extra, rate, q, v, tau, h):
    """One RK4 step of size h under tau, in place on q, v. Returns 4 (evaluations)."""
    n = q.shape[0]
    ws = workspace(n)
    vec = ws[1]
    k1, k2, k3, k4 = vec[0], vec[1], vec[2], vec[3]
    qt, v2, v3, v4 = vec[8], vec[9], vec[10], vec[11]
    half = 0.5 * h
    accel_rate_into(chain, extra, rate, q, v, tau, k1, ws)
    for i in range(n):
        v2[i] = v[i] + half * k1[i]
        qt[i] = q[i] + half * v[i]
    accel_rate_into(chain, extra, rate, qt, v2, tau, k2, ws)
    for i in range(n):
        v3[i] = v[i] + half * k2[i]
        qt[i] = q[i] + half * v2[i]
    accel_rate_into(chain, extra, rate, qt, v3, tau, k3, ws)
    for i in range(n):
        v4[i] = v[i] + h * k3[i]
        qt[i] = q[i] + h * v3[i]
    accel_rate_into(chain, extra, rate, qt, v4, tau, k4, ws)
    sixth = h / 6.0
    for i in range(n):
        q[i] = q[i] + sixth * (v[i] + 2.0 * (v2[i] + v3[i]) + v4[i])
        v[i] = v[i] + sixth * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i])
    return 4
