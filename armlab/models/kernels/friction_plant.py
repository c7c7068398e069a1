"""The arm with joint damping and smooth Coulomb + viscous friction, stepped stiffly.

M(q) qdd + C(q, qd) qd + G_links(q) + G_s(q) + D qd + b qd + c tanh(qd / v_eps) = tau:
(2.5) with the S1 spring (2.3)-(2.4), the URDF's joint damping D and the friction of
:class:`armlab.models.plant_effects.JointFriction` (the same formula, per joint).

Why a stiff step: on the light wrist (W2: ~3e-4 kg m^2 about its axis) the damping
alone has a time constant I / D of 0.4 ms, and the smoothed Coulomb term's slope
c / v_eps near qd = 0 makes it ~1e-5 s (c = 0.3 N m, v_eps = 0.01 rad/s). An explicit
integrator must step below those times; an error-controlled one does the same in the
stick phases. The friction and damping are diagonal in qd, so they can be taken
implicitly at the price of one 7x7 solve: the linearly implicit (Rosenbrock) Euler
step

    (M(q) + h K(qd)) (qd+ - qd) = h (tau - C qd - G_links - G_s - D qd - F(qd)),
    K = diag(D + b + c sech^2(qd / v_eps) / v_eps),        q+ = q + h qd+,

is stable for any friction level (a damped mode is relaxed, never amplified) and
first order in h; the rest of the dynamics (inertia, Coriolis, gravity, spring) is
taken explicitly, as in semi-implicit Euler. M and C qd + G come from one RNEA pass
with n tangent lanes (lane j's direction is qdd = e_j, so its derivative is M's
column j): :func:`armlab.models.kernels.rnea.rnea_into`, read from the same
Pinocchio model (the URDF) as every kernel. The step size is chosen by an accuracy
study against Drake's error-controlled integration of the MultibodyPlant
(:mod:`armlab.diagrams.executed_motion`).

Reference for the forces: ``JointFriction.torque`` (tests: equal to round-off).
"""

from __future__ import annotations

import math

import numpy as np

from armlab.models.kernels.rnea import rnea_into, rnea_workspace
from armlab.models.kernels.spring import spring_torque
from armlab.models.numba_cache import njit


def plant_extra(spring, site: int, damping, viscous, coulomb, velocity_scale: float):
    """The non-link forces as the kernels take them: (spring vector, spring joint,
    D (n,), b (n,), c (n,), 1 / v_eps)."""
    return (np.ascontiguousarray(spring, dtype=float), int(site),
            np.ascontiguousarray(damping, dtype=float),
            np.ascontiguousarray(viscous, dtype=float),
            np.ascontiguousarray(coulomb, dtype=float), 1.0 / float(velocity_scale))


@njit(cache=True)
def plant_workspace(n):
    """Work arrays of :func:`implicit_step_into`: the RNEA's (n lanes), the lane
    directions (qdd = e_j), tau, M, the system matrix and two n-vectors."""
    da = np.zeros((n, n))
    for j in range(n):
        da[j, j] = 1.0
    return (rnea_workspace(n, n), np.zeros((n, n)), da, np.empty(n), np.empty((n, n)),
            np.empty((n, n)), np.empty((2, n)))


@njit(cache=True, inline="always")
def friction_force(b, c, inv_eps, v):
    """b v + c tanh(v / v_eps): the torque friction takes from the joint (>= 0 along v)."""
    return b * v + c * math.tanh(v * inv_eps)


@njit(cache=True)
def implicit_step_into(chain, extra, q, v, tau, h, ws):
    """(q, v) <- one linearly implicit Euler step of size h under the held torque tau
    (module docstring). Returns False if the system matrix is not positive definite
    (a diverged state), True otherwise."""
    spring, site, damping, visc, coul, inv_eps = extra
    rws, zero, da, bias, Mcol, S, vec = ws
    rhs, dv = vec[0], vec[1]
    n = q.shape[0]
    for i in range(n):
        dv[i] = 0.0  # a = 0: the RNEA's value is the bias C qd + G_links
    rnea_into(chain, q, v, dv, n, zero, zero, da, bias, Mcol, rws)
    if spring[5] > 0.0:
        bias[site] += spring_torque(spring, q[site])
    for i in range(n):
        vi = v[i]
        th = math.tanh(vi * inv_eps)
        rhs[i] = h * (tau[i] - bias[i] - damping[i] * vi - visc[i] * vi - coul[i] * th)
        for j in range(n):
            S[i, j] = Mcol[j, i]
        S[i, i] += h * (damping[i] + visc[i] + coul[i] * (1.0 - th * th) * inv_eps)
    # Cholesky S = L L^T in place (lower triangle), then two triangular solves
    for j in range(n):
        d = S[j, j]
        for k in range(j):
            d -= S[j, k] * S[j, k]
        if not d > 0.0:
            return False
        d = math.sqrt(d)
        S[j, j] = d
        for i in range(j + 1, n):
            s = S[i, j]
            for k in range(j):
                s -= S[i, k] * S[j, k]
            S[i, j] = s / d
    for i in range(n):
        s = rhs[i]
        for k in range(i):
            s -= S[i, k] * dv[k]
        dv[i] = s / S[i, i]
    for i in range(n - 1, -1, -1):
        s = dv[i]
        for k in range(i + 1, n):
            s -= S[k, i] * dv[k]
        dv[i] = s / S[i, i]
    for i in range(n):
        v[i] += dv[i]
        q[i] += h * v[i]
    return True


@njit(cache=True)
def _step_kernel(chain, extra, q, v, tau, h, steps):
    ws = plant_workspace(q.shape[0])
    for _ in range(steps):
        if not implicit_step_into(chain, extra, q, v, tau, h, ws):
            return False
    return True


def step(chain, extra, q, v, tau, h: float, steps: int = 1):
    """(q, v) after ``steps`` implicit steps under a held tau (copies; for tests)."""
    q = np.array(q, dtype=float)
    v = np.array(v, dtype=float)
    ok = _step_kernel(chain, extra, q, v, np.ascontiguousarray(tau, dtype=float), float(h),
                      int(steps))
    return q, v, bool(ok)
