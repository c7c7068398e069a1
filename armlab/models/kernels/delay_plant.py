"""The robot side of the delayed loop (3.7) over one control period, compiled: the
plant (2.5) with its friction and saturation, the robot's local loop and its
momentum observer, at fixed sub-steps.

Over a period [t_k, t_k + Ts) the remote torque u that arrives through the line is
held (the zero-order hold of (3.7)); what the robot adds varies with the state:

    tau_act = sat(u + G_r(q) - b qd + k (q_ref + qd_ref s - q) - r),   s = t - t_k,
    r = K_I (M_r(q) qd - xi),    xi' = tau_act + C_r(q, qd)^T qd - G_r(q) + r,
    M(q) qdd + C(q, qd) qd + G(q) + G_s(q) + D qd + b_f qd + c tanh(qd / v_eps) = tau_act,

the first line :class:`armlab.controllers.local_loop.LocalJointLoop` (gravity of the
robot's own model, damping, the stiffness to the predicted state; ``sat`` the
``saturate`` switch's :class:`~armlab.models.plant_effects.TorqueSaturation`), the second
:class:`armlab.controllers.local_observer.LocalMomentumObserver` (De Luca's
generalized-momentum residual), the third the MultibodyPlant with
:class:`armlab.models.plant_effects.JointFriction` (the plant's constants: the same
URDF read through :class:`~armlab.models.kernels.chain.ChainConstants`, payload and
rotor inertia in the link constants, :class:`armlab.models.realistic_plant.PlantModel`).
Each term is off when its part is. The plant itself takes tau_act clamped at its
actuators' effort limits whatever the switch: the MultibodyPlant clamps its actuation
input so (the observer and the logs see tau_act as the local loop sends it).

The impedance baseline's robot side (:func:`impedance_into`) replaces the first line:
no torque crosses the delay, the desired path does, sent D^ ahead, and the robot holds
the arm on the sample that arrives, [q_d; qd_d; qdd_d] held over the period,

    tau_act = sat(G_r(q) + K (q_d - q) + B (qd_d - qd) + M_r(q) qdd_d),

:class:`armlab.controllers.local_loop.LocalImpedance` (no observer, no local loop).

Where the robot senses as its firmware does, the first two lines read its encoders'
held [q_k; v_k] in place of (q, qd) (:func:`robot_reads`; the ticks at which they
change: :mod:`armlab.models.kernels.delay_ticks`); the plant integrates its own state.

C_r^T qd without forming C: Pinocchio's C satisfies dM/dt = C + C^T, so
C^T qd = dM/dt qd - C qd, with dM/dt qd the q-tangent (along qd) of the gravity-free
RNEA at (q, 0, qdd = qd), whose value is M qd, and C qd + G the RNEA at (q, qd, 0).

Three schemes (:data:`RK4`, :data:`IMPLICIT_EULER`, :data:`EXTRAPOLATED_EULER`), each
over ``substeps`` equal steps aligned with the period (the held torque switches only at
period boundaries):

* RK4 on (q, qd, xi) for a non-stiff plant (no friction, no URDF damping): the
  fastest rates are the observer's K_I (200 1/s) and the local damping's (63 1/s on
  Baxter), so a 1 ms step has lambda h <= 0.2, far inside RK4's region.
* the linearly implicit Euler step of :mod:`armlab.models.kernels.friction_plant`
  (friction and URDF damping implicit) when they make the plant stiff, the robot
  side's torque and the observer taken explicitly at the start of each step;
* that step extrapolated (Richardson: two half steps against one), second order on
  smooth stretches, the stiff modes still damped.
"""

from __future__ import annotations

import numpy as np

from armlab.models.kernels.aba import aba_into, aba_workspace
from armlab.models.kernels.friction_plant import (
    friction_force,
    implicit_step_into,
    plant_workspace,
)
from armlab.models.kernels.rnea import rnea_into, rnea_workspace
from armlab.models.kernels.spring import spring_torque
from armlab.models.numba_cache import njit

#: The schemes' codes.
RK4, IMPLICIT_EULER, EXTRAPOLATED_EULER = 0, 1, 2
#: The robot side's law (the side's last entry): the local loop around the remote
#: torque, or the joint impedance around the path sent ahead (with the path's
#: acceleration fed forward, or without).
LOCAL_LOOP, IMPEDANCE, IMPEDANCE_FF = 0, 1, 2


@njit(cache=True)
def side_workspace(n):
    """Work arrays: the RNEAs' (one lane), the lane direction, 12 n-vectors, the ABA's,
    the implicit step's."""
    return (rnea_workspace(n, 1), np.zeros((1, n)), np.zeros((1, n)), np.empty((12, n)),
            aba_workspace(n), plant_workspace(n))


@njit(cache=True)
def impedance_into(side, q, v, ref, tau, ws):
    """tau <- the robot's joint impedance around the path sample that arrives,
    ``ref`` = [q_d; qd_d; qdd_d] (held over the period):

        tau = G_r(q) + K (q_d - q) + B (qd_d - qd) [+ M_r(q) qdd_d]

    (:class:`armlab.controllers.local_loop.LocalImpedance`; K, B in the side's
    stiffness and damping slots, the feed-forward with :data:`IMPEDANCE_FF`).
    G_r + M_r qdd_d is one RNEA of the robot's model at (q, 0, qdd_d), the S1 spring
    added; not saturated (the caller clamps)."""
    rchain, rspring, rsite, b, k, law = side[0], side[2], side[3], side[8], side[9], side[13]
    rws, _, zero, vec, _, _ = ws
    n = q.shape[0]
    z, a, g = vec[3], vec[9], vec[0]
    for i in range(n):
        z[i] = 0.0
        a[i] = ref[2 * n + i] if law == IMPEDANCE_FF else 0.0
    rnea_into(rchain, q, z, a, 0, zero, zero, zero, g, zero, rws)
    if rspring[5] > 0.0:
        g[rsite] += spring_torque(rspring, q[rsite])
    for i in range(n):
        tau[i] = g[i] + k[i] * (ref[i] - q[i]) + b[i] * (ref[n + i] - v[i])


@njit(cache=True)
def actuator_into(side, q, v, xi, u, ref, s, tau, ws):
    """tau <- tau_act at (q, qd, xi) under the held u and reference (module docstring);
    ``s`` the time since the period began. Also leaves G_r in vec[0] and M_r qd,
    dM_r/dt qd in vec[1], vec[2] when the observer is on. With the impedance law
    (side[13], :func:`impedance_into`) u is unused and ``ref`` is the path sample."""
    (rchain, rchain0, rspring, rsite, gravity, observer, stiff, saturate, b, k, gain,
     lim, _) = side[:13]
    n = q.shape[0]
    if side[13] != LOCAL_LOOP:
        impedance_into(side, q, v, ref, tau, ws)
        if saturate:
            for i in range(n):
                tau[i] = min(max(tau[i], -lim[i]), lim[i])
        return
    rws, dq, zero, vec, _, _ = ws
    G, Mv, z = vec[0], vec[1], vec[3]
    for i in range(n):
        z[i] = 0.0
        tau[i] = u[i] - b[i] * v[i]
    if gravity:
        rnea_into(rchain, q, z, z, 0, zero, zero, zero, G, zero, rws)
        if rspring[5] > 0.0:
            G[rsite] += spring_torque(rspring, q[rsite])
        for i in range(n):
            tau[i] += G[i]
    if stiff:
        for i in range(n):
            tau[i] += k[i] * (ref[i] + ref[n + i] * s - q[i])
    if observer:
        for i in range(n):
            dq[0, i] = v[i]
        rnea_into(rchain0, q, z, v, 1, dq, zero, zero, Mv, vec[2:3], rws)
        for i in range(n):
            tau[i] -= gain[i] * (Mv[i] - xi[i])
    if saturate:
        for i in range(n):
            tau[i] = min(max(tau[i], -lim[i]), lim[i])


@njit(cache=True)
def observer_rate_into(side, q, v, xi, tau, dxi, ws):
    """dxi <- xi' = tau_act + C_r^T qd - G_r + r, after :func:`actuator_into` at the same
    state (its G_r, M_r qd and dM_r/dt qd are reused)."""
    rchain, rspring, rsite, gain = side[0], side[2], side[3], side[10]
    rws, _, zero, vec, _, _ = ws
    n = q.shape[0]
    Mv, Mdv, z, cg = vec[1], vec[2], vec[3], vec[4]
    rnea_into(rchain, q, v, z, 0, zero, zero, zero, cg, zero, rws)  # C qd + G_links
    if rspring[5] > 0.0:
        cg[rsite] += spring_torque(rspring, q[rsite])
    for i in range(n):
        dxi[i] = tau[i] + Mdv[i] - cg[i] + gain[i] * (Mv[i] - xi[i])


@njit(cache=True)
def robot_reads(side, q, v):
    """What the robot side's loop and observer read: its encoders' held [q_k; v_k]
    (``side[15]``, when ``side[14]``: :mod:`armlab.models.kernels.encoder`) or the
    plant's own state."""
    if side[14]:
        return side[15][0], side[15][1]
    return q, v


@njit(cache=True)
def _rates(pchain, pextra, side, q, v, xi, u, ref, s, a, dxi, ws):
    """(qdd, xi') of the whole robot side at one state (the RK4 stages)."""
    spring, site, damping, visc, coul, inv_eps = pextra
    vec, aws = ws[3], ws[4]
    tau, net = vec[5], vec[6]
    rq, rv = robot_reads(side, q, v)
    actuator_into(side, rq, rv, xi, u, ref, s, tau, ws)
    n = q.shape[0]
    if side[5]:
        observer_rate_into(side, rq, rv, xi, tau, dxi, ws)
    plim = side[12]
    for i in range(n):
        net[i] = (min(max(tau[i], -plim[i]), plim[i])
                  - friction_force(damping[i] + visc[i], coul[i], inv_eps, v[i]))
    if spring[5] > 0.0:
        net[site] -= spring_torque(spring, q[site])
    aba_into(pchain, q, v, net, a, aws)


@njit(cache=True)
def rk4_period(pchain, pextra, side, q, v, xi, u, ref, h, substeps, ws, st, s_start=0.0):
    """(q, qd, xi) <- after ``substeps`` RK4 steps of h / substeps (in place), from
    ``s_start`` into the period; ``st``: (13, n) stage arrays."""
    n = q.shape[0]
    dt = h / substeps
    qs, vs, xs = st[0], st[1], st[2]
    for m in range(substeps):
        s0 = s_start + m * dt
        for stage in range(4):
            c = 0.0 if stage == 0 else (dt if stage == 3 else 0.5 * dt)
            if stage == 0:
                for i in range(n):
                    qs[i], vs[i], xs[i] = q[i], v[i], xi[i]
            else:
                kq, ka, kx = st[3 * stage], st[3 * stage + 1], st[3 * stage + 2]
                for i in range(n):
                    qs[i] = q[i] + c * kq[i]
                    vs[i] = v[i] + c * ka[i]
                    xs[i] = xi[i] + c * kx[i]
            kq = st[3 * stage + 3]
            for i in range(n):
                kq[i] = vs[i]
            _rates(pchain, pextra, side, qs, vs, xs, u, ref, s0 + c,
                   st[3 * stage + 4], st[3 * stage + 5], ws)
        for i in range(n):
            q[i] += dt / 6.0 * (st[3, i] + 2.0 * (st[6, i] + st[9, i]) + st[12, i])
            v[i] += dt / 6.0 * (st[4, i] + 2.0 * (st[7, i] + st[10, i]) + st[13, i])
            xi[i] += dt / 6.0 * (st[5, i] + 2.0 * (st[8, i] + st[11, i]) + st[14, i])


@njit(cache=True)
def implicit_step(pchain, pextra, side, q, v, xi, u, ref, s, dt, ws):
    """(q, qd, xi) <- one linearly implicit Euler step of dt from time s into the
    period (module docstring); False if its system matrix is not positive definite."""
    n = q.shape[0]
    vec, pws = ws[3], ws[5]
    tau, dxi, act = vec[5], vec[7], vec[8]
    rq, rv = robot_reads(side, q, v)
    actuator_into(side, rq, rv, xi, u, ref, s, tau, ws)
    if side[5]:
        observer_rate_into(side, rq, rv, xi, tau, dxi, ws)
    plim = side[12]
    for i in range(n):
        act[i] = min(max(tau[i], -plim[i]), plim[i])
    if not implicit_step_into(pchain, pextra, q, v, act, dt, pws):
        return False
    if side[5]:
        for i in range(n):
            xi[i] += dt * dxi[i]
    return True


@njit(cache=True)
def implicit_period(pchain, pextra, side, q, v, xi, u, ref, h, substeps, ws, s_start=0.0):
    """(q, qd, xi) <- after ``substeps`` linearly implicit Euler steps from ``s_start``
    into the period; False on a failed step."""
    dt = h / substeps
    for m in range(substeps):
        if not implicit_step(pchain, pextra, side, q, v, xi, u, ref, s_start + m * dt, dt,
                             ws):
            return False
    return True


@njit(cache=True)
def _extrapolated_step(pchain, pextra, side, q, v, xi, u, ref, s0, dt, ws, st):
    """One extrapolated step of dt into st rows 0-2 (the step is not applied); returns
    (ok, error estimate: max over joints of |dq| and |dqd| h_ref of the Euler step)."""
    n = q.shape[0]
    q1, v1, x1, q2, v2, x2 = st[3], st[4], st[5], st[0], st[1], st[2]
    for i in range(n):
        q1[i], v1[i], x1[i] = q[i], v[i], xi[i]
        q2[i], v2[i], x2[i] = q[i], v[i], xi[i]
    if not implicit_step(pchain, pextra, side, q1, v1, x1, u, ref, s0, dt, ws):
        return False, 0.0
    for half in range(2):
        if not implicit_step(pchain, pextra, side, q2, v2, x2, u, ref,
                             s0 + 0.5 * dt * half, 0.5 * dt, ws):
            return False, 0.0
    err = 0.0
    for i in range(n):
        err = max(err, abs(q2[i] - q1[i]), abs(v2[i] - v1[i]) * ERROR_HORIZON_S)
        q2[i] = 2.0 * q2[i] - q1[i]
        v2[i] = 2.0 * v2[i] - v1[i]
        x2[i] = 2.0 * x2[i] - x1[i]
    return True, err


#: The error estimate weighs a velocity error by this time, s (what it becomes in
#: position over one 10 ms period).
ERROR_HORIZON_S = 0.01


@njit(cache=True)
def extrapolated_period(pchain, pextra, side, q, v, xi, u, ref, h, substeps, tol, ws, st,
                        s_start=0.0):
    """(q, qd, xi) <- over the period by extrapolated linearly implicit Euler steps:
    each step of dt is 2 X_{dt/2, dt/2} - X_dt (Richardson's extrapolation of the
    first-order step, the T22 of Deuflhard's linearly implicit Euler extrapolation,
    second order; its stability function 2 / (1 - z/2)^2 - 1 / (1 - z) tends to 0 as
    z -> -inf, so the stiff friction modes stay damped). The difference of the two
    Euler results estimates the Euler step's error: a step whose estimate exceeds
    ``tol`` is halved (down to h / (substeps 2^10), then taken), the next one doubled
    back up to h / substeps, landing on the period's end (``s_start``: where h begins
    in the period). ``st``: (15, n) work rows. False on a failed step."""
    n = q.shape[0]
    big = h / substeps
    small = big / 1024.0
    dt, s = big, 0.0
    while s < h * (1.0 - 1e-12):
        dt = min(dt, h - s)
        ok, err = _extrapolated_step(pchain, pextra, side, q, v, xi, u, ref, s_start + s, dt,
                                     ws, st)
        if not ok:
            return False
        if err > tol and dt > small:
            dt *= 0.5
            continue
        for i in range(n):
            q[i], v[i], xi[i] = st[0, i], st[1, i], st[2, i]
        s += dt
        if err < 0.25 * tol:
            dt = min(2.0 * dt, big)
    return True


@njit(cache=True)
def advance_period(scheme, pchain, pextra, side, q, v, xi, u, ref, h, substeps, tol, ws,
                   st, applied):
    """One period of the robot side under held ``u`` and ``ref``, then ``applied`` <-
    tau_act at the period's end under the same held inputs (what the loop's logger
    reads at t_{k+1} before the line updates). Returns False on a failed step."""
    ok = True
    if scheme == RK4:
        rk4_period(pchain, pextra, side, q, v, xi, u, ref, h, substeps, ws, st)
    elif scheme == EXTRAPOLATED_EULER:
        ok = extrapolated_period(pchain, pextra, side, q, v, xi, u, ref, h, substeps, tol,
                                 ws, st)
    else:
        ok = implicit_period(pchain, pextra, side, q, v, xi, u, ref, h, substeps, ws)
    rq, rv = robot_reads(side, q, v)
    actuator_into(side, rq, rv, xi, u, ref, 0.0, applied, ws)
    return ok


def new_workspace(n: int):
    """(workspace, RK4 stage arrays) for :func:`advance_period`."""
    return side_workspace(n), np.zeros((15, n))
