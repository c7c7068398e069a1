"""Forward dynamics qdd = M(q)^-1 (tau - C(q, qd) qd - G_links(q)) of (2.5), compiled.

The articulated-body algorithm (Featherstone, *Rigid Body Dynamics Algorithms*, 2008,
Table 7.1) for a serial chain of revolute-z joints, in the link frames (Pinocchio's
``Convention.LOCAL``), as one Numba function: the same algorithm as
``pinocchio.aba``, so the two agree to round-off (tests/models/test_compiled_aba.py:
<= 1e-12 relative over random states), without the ~4 us of Python binding overhead
per call that dominates a 7-DOF ``pinocchio.aba`` from Python. It exists for the
predictor's roll-out (:mod:`armlab.controllers.predictor_kernels`), which makes ~100
forward-dynamics evaluations per control step.

Conventions. A spatial motion is (linear, angular) at the frame's origin; a spatial
inertia is the symmetric block matrix [[A, B], [B^T, C]] (f_lin = A v + B w,
f_ang = B^T v + C w), for a rigid body A = m 1, B = -m [c]x, C = I_c - m [c]x [c]x.
Joint i's frame sits at P_i in its parent's, rotated by R_i = R0_i Rz(q_i); its motion
subspace is S = (0, 0, 0, 0, 0, 1). Gravity enters as the base's acceleration -g.
Every constant comes from :class:`armlab.models.compiled.ChainConstants` (the
Pinocchio model, i.e. the URDF); the S1 spring and joint damping are the caller's.
"""

from __future__ import annotations

import math

import numpy as np
from armlab.models.numba_cache import njit

from armlab.models.compiled import ChainConstants, v_add, v_cross, v_dot, v_mat, v_mat_T


def chain_tuple(c: ChainConstants) -> tuple:
    """The constants as the kernels take them: (R0, P, mass, com, inertia, armature, g)."""
    return (c.R0, c.P, c.mass, c.com, c.inertia, c.armature, c.gravity)


@njit(cache=True)
def aba_workspace(n):
    """Work arrays of :func:`aba_into` for an n-joint chain (allocate once, reuse)."""
    return (np.empty((n, 3, 3)),        # R_i = R0_i Rz(q_i)
            np.empty((3, n, 3, 3)),     # articulated inertia blocks A, B, C
            np.empty((6, n, 3)),        # bias force (lin, ang), c_i (lin, ang), U_i (lin, ang)
            np.empty((2, n)),           # D_i, u_i
            np.empty((8, 3, 3)))        # 3x3 temporaries


@njit(cache=True, inline="always")
def _sandwich(R, M, tmp, out):
    """out = R M R^T (3x3)."""
    for r in range(3):
        for k in range(3):
            tmp[r, k] = M[r, 0] * R[k, 0] + M[r, 1] * R[k, 1] + M[r, 2] * R[k, 2]
    for r in range(3):
        for k in range(3):
            out[r, k] = R[r, 0] * tmp[0, k] + R[r, 1] * tmp[1, k] + R[r, 2] * tmp[2, k]


@njit(cache=True, inline="always")
def _store(X, i, x):
    X[i, 0] = x[0]
    X[i, 1] = x[1]
    X[i, 2] = x[2]


@njit(cache=True, inline="always")
def _load(X, i):
    return (X[i, 0], X[i, 1], X[i, 2])


@njit(cache=True)
def aba_into(chain, q, v, tau, qdd, ws):
    """ABA for one state: writes qdd (n,) for q, v, tau (n,) (1-D, any stride); ``ws`` from
    :func:`aba_workspace`; ``chain`` from :func:`chain_tuple`."""
    R0, P, mass, com, inertia, armature, grav = chain
    Rs, mats, vecs, scal, tmp = ws
    A, B, C = mats[0], mats[1], mats[2]
    pl, pa, cl, ca, Ul, Ua = vecs[0], vecs[1], vecs[2], vecs[3], vecs[4], vecs[5]
    n = q.shape[0]
    # ---- pass 1 (root to tip): velocities, bias accelerations c_i, bias forces, I_i
    lv = (0.0, 0.0, 0.0)
    w = (0.0, 0.0, 0.0)
    for i in range(n):
        c = math.cos(q[i])
        s = math.sin(q[i])
        R = Rs[i]
        for r in range(3):
            R[r, 0] = R0[i, r, 0] * c + R0[i, r, 1] * s
            R[r, 1] = R0[i, r, 1] * c - R0[i, r, 0] * s
            R[r, 2] = R0[i, r, 2]
        p = (P[i, 0], P[i, 1], P[i, 2])
        lv = v_mat_T(R, v_add(lv, v_cross(w, p)))
        w = v_mat_T(R, w)
        vi = v[i]
        # c_i = v_i x S qd_i
        _store(cl, i, (lv[1] * vi, -lv[0] * vi, 0.0))
        _store(ca, i, (w[1] * vi, -w[0] * vi, 0.0))
        w = (w[0], w[1], w[2] + vi)
        m = mass[i]
        cm = (com[i, 0], com[i, 1], com[i, 2])
        Ic = inertia[i]
        # rigid-body inertia about the link frame's origin
        cc = v_dot(cm, cm)
        for r in range(3):
            for k in range(3):
                A[i, r, k] = 0.0
                C[i, r, k] = Ic[r, k] - m * cm[r] * cm[k]
            A[i, r, r] = m
            C[i, r, r] += m * cc
        B[i, 0, 0], B[i, 0, 1], B[i, 0, 2] = 0.0, m * cm[2], -m * cm[1]
        B[i, 1, 0], B[i, 1, 1], B[i, 1, 2] = -m * cm[2], 0.0, m * cm[0]
        B[i, 2, 0], B[i, 2, 1], B[i, 2, 2] = m * cm[1], -m * cm[0], 0.0
        # bias force v_i x* (I_i v_i)
        hl = v_add(lv, v_cross(w, cm))
        hl = (m * hl[0], m * hl[1], m * hl[2])
        ha = v_add(v_cross(cm, hl), v_mat(Ic, w))
        _store(pl, i, v_cross(w, hl))
        _store(pa, i, v_add(v_cross(lv, hl), v_cross(w, ha)))
    # ---- pass 2 (tip to root): articulated inertias and bias forces
    Dv, uv = scal[0], scal[1]
    Aa, Ba, Ca, T, Ar, Br, Cr, AX = (tmp[0], tmp[1], tmp[2], tmp[3], tmp[4], tmp[5],
                                     tmp[6], tmp[7])
    XB = Aa  # Aa is dead once rotated
    for i in range(n - 1, -1, -1):
        ul = (B[i, 0, 2], B[i, 1, 2], B[i, 2, 2])   # U = I^A S
        ua = (C[i, 0, 2], C[i, 1, 2], C[i, 2, 2])
        _store(Ul, i, ul)
        _store(Ua, i, ua)
        D = C[i, 2, 2] + armature[i]
        u = tau[i] - pa[i, 2]
        Dv[i] = D
        uv[i] = u
        if i == 0:
            break
        inv = 1.0 / D
        # I^a = I^A - U U^T / D
        for r in range(3):
            for k in range(3):
                Aa[r, k] = A[i, r, k] - ul[r] * ul[k] * inv
                Ba[r, k] = B[i, r, k] - ul[r] * ua[k] * inv
                Ca[r, k] = C[i, r, k] - ua[r] * ua[k] * inv
        # p^a = p^A + I^a c + U u / D
        cli, cai = _load(cl, i), _load(ca, i)
        uD = u * inv
        fl = v_add(v_add(_load(pl, i), v_add(v_mat(Aa, cli), v_mat(Ba, cai))),
                   (ul[0] * uD, ul[1] * uD, ul[2] * uD))
        fa = v_add(v_add(_load(pa, i), v_add(v_mat_T(Ba, cli), v_mat(Ca, cai))),
                   (ua[0] * uD, ua[1] * uD, ua[2] * uD))
        # to the parent: force at the parent's origin, inertia rotated then shifted
        R = Rs[i]
        p = (P[i, 0], P[i, 1], P[i, 2])
        fl = v_mat(R, fl)
        fa = v_add(v_mat(R, fa), v_cross(p, fl))
        j = i - 1
        _store(pl, j, v_add(_load(pl, j), fl))
        _store(pa, j, v_add(_load(pa, j), fa))
        _sandwich(R, Aa, T, Ar)
        _sandwich(R, Ba, T, Br)
        _sandwich(R, Ca, T, Cr)
        # shift by p: [[1, 0], [X, 1]] I [[1, -X], [0, 1]] with X = [p]x gives
        # A_p = A, B_p = B - A X, C_p = C + X B + (X B)^T - X A X.
        # Row r of A X is -(p x A[r])^T; column k of X Y is p x Y[:, k].
        for r in range(3):
            ax = v_cross(p, (Ar[r, 0], Ar[r, 1], Ar[r, 2]))
            AX[r, 0], AX[r, 1], AX[r, 2] = -ax[0], -ax[1], -ax[2]
        for k in range(3):
            xb = v_cross(p, (Br[0, k], Br[1, k], Br[2, k]))
            xax = v_cross(p, (AX[0, k], AX[1, k], AX[2, k]))
            for r in range(3):
                XB[r, k] = xb[r]
                T[r, k] = xax[r]
        for r in range(3):
            for k in range(3):
                A[j, r, k] += Ar[r, k]
                B[j, r, k] += Br[r, k] - AX[r, k]
                C[j, r, k] += Cr[r, k] + XB[r, k] + XB[k, r] - T[r, k]
    # ---- pass 3 (root to tip): accelerations
    al = (-grav[0], -grav[1], -grav[2])
    aw = (0.0, 0.0, 0.0)
    for i in range(n):
        R = Rs[i]
        p = (P[i, 0], P[i, 1], P[i, 2])
        al = v_add(v_mat_T(R, v_add(al, v_cross(aw, p))), _load(cl, i))
        aw = v_add(v_mat_T(R, aw), _load(ca, i))
        a = (uv[i] - v_dot(_load(Ul, i), al) - v_dot(_load(Ua, i), aw)) / Dv[i]
        qdd[i] = a
        aw = (aw[0], aw[1], aw[2] + a)


@njit(cache=True)
def _aba_batch(chain, q, v, tau, qdd):
    ws = aba_workspace(q.shape[1])
    for k in range(q.shape[0]):
        aba_into(chain, q[k], v[k], tau[k], qdd[k], ws)


class CompiledABA:
    """``pinocchio.aba`` for a serial revolute-z chain, compiled, batched.

    Args:
        model: a Pinocchio model (e.g. ``ArmDynamics(...).model``), read once: a later
            change to the model is not seen.
    """

    def __init__(self, model):
        self.constants = ChainConstants.from_model(model, "the compiled ABA")
        self.n = self.constants.n
        self.chain = chain_tuple(self.constants)

    def __call__(self, q, v, tau) -> np.ndarray:
        """qdd for q, v, tau of shape (n,) or (M, n) (links only: no spring, no damping)."""
        q, v, tau = (np.ascontiguousarray(x, dtype=float) for x in (q, v, tau))
        single = q.ndim == 1
        q2, v2, t2 = (x.reshape(-1, self.n) for x in (q, v, tau))
        out = np.empty(q2.shape)
        _aba_batch(self.chain, q2, v2, t2, out)
        return out[0] if single else out
