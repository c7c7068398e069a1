"""Forward dynamics qdd = M(q)^-1 (tau - C(q, qd) qd - G_links(q)) of (2.5), compiled.

The articulated-body algorithm (Featherstone, *Rigid Body Dynamics Algorithms*, 2008,
Table 7.1) for a serial chain of revolute-z joints (any revolute arm, once
:class:`~armlab.models.kernels.chain.ChainConstants` has canonicalized it), in the
link frames (Pinocchio's ``Convention.LOCAL``), as one Numba function: the same
algorithm as ``pinocchio.aba`` (the reference, :func:`armlab.models.kernels.reference.aba`),
so the two agree to round-off (tests/models/kernels/test_aba.py: <= 1e-12 relative
over random states), without the ~4 us of Python binding overhead per call that
dominates a 7-DOF ``pinocchio.aba`` from Python. It exists for the predictor's
roll-out (f(X, U) of (3.1), :mod:`armlab.models.kernels.arm_model`), which makes ~100
forward-dynamics evaluations per control step.

Conventions. A spatial motion is (linear, angular) at the frame's origin; a spatial
inertia is the symmetric block matrix [[A, B], [B^T, C]] (f_lin = A v + B w,
f_ang = B^T v + C w), for a rigid body A = m 1, B = -m [c]x, C = I_c - m [c]x [c]x.
Joint i's frame sits at P_i in its parent's, rotated by R_i = R0_i Rz(q_i); its motion
subspace is S = (0, 0, 0, 0, 0, 1). Gravity enters as the base's acceleration -g.
Every constant comes from :class:`~armlab.models.kernels.chain.ChainConstants` (the
Pinocchio model, i.e. the URDF), armature included; the S1 spring and joint damping
are the caller's.
"""

from __future__ import annotations

import math

import numpy as np

from armlab.models.kernels.chain import ChainConstants
from armlab.models.kernels.vec3 import add, cross, dot, get, mat, mat_T, put
from armlab.models.numba_cache import njit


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


@njit(cache=True)
def aba_into(chain, q, v, tau, qdd, ws):
    """ABA for one state: writes qdd (n,) for q, v, tau (n,) (1-D, any stride); ``ws`` from
    :func:`aba_workspace`; ``chain``: :attr:`ChainConstants.packed`."""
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
        lv = mat_T(R, add(lv, cross(w, p)))
        w = mat_T(R, w)
        vi = v[i]
        # c_i = v_i x S qd_i
        put(cl, i, (lv[1] * vi, -lv[0] * vi, 0.0))
        put(ca, i, (w[1] * vi, -w[0] * vi, 0.0))
        w = (w[0], w[1], w[2] + vi)
        m = mass[i]
        cm = (com[i, 0], com[i, 1], com[i, 2])
        Ic = inertia[i]
        # rigid-body inertia about the link frame's origin
        cc = dot(cm, cm)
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
        hl = add(lv, cross(w, cm))
        hl = (m * hl[0], m * hl[1], m * hl[2])
        ha = add(cross(cm, hl), mat(Ic, w))
        put(pl, i, cross(w, hl))
        put(pa, i, add(cross(lv, hl), cross(w, ha)))
    # ---- pass 2 (tip to root): articulated inertias and bias forces
    Dv, uv = scal[0], scal[1]
    Aa, Ba, Ca, T, Ar, Br, Cr, AX = (tmp[0], tmp[1], tmp[2], tmp[3], tmp[4], tmp[5],
                                     tmp[6], tmp[7])
    XB = Aa  # Aa is dead once rotated
    for i in range(n - 1, -1, -1):
        ul = (B[i, 0, 2], B[i, 1, 2], B[i, 2, 2])   # U = I^A S
        ua = (C[i, 0, 2], C[i, 1, 2], C[i, 2, 2])
        put(Ul, i, ul)
        put(Ua, i, ua)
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
        cli, cai = get(cl, i), get(ca, i)
        uD = u * inv
        fl = add(add(get(pl, i), add(mat(Aa, cli), mat(Ba, cai))),
                   (ul[0] * uD, ul[1] * uD, ul[2] * uD))
        fa = add(add(get(pa, i), add(mat_T(Ba, cli), mat(Ca, cai))),
                   (ua[0] * uD, ua[1] * uD, ua[2] * uD))
        # to the parent: force at the parent's origin, inertia rotated then shifted
        R = Rs[i]
        p = (P[i, 0], P[i, 1], P[i, 2])
        fl = mat(R, fl)
        fa = add(mat(R, fa), cross(p, fl))
        j = i - 1
        put(pl, j, add(get(pl, j), fl))
        put(pa, j, add(get(pa, j), fa))
        _sandwich(R, Aa, T, Ar)
        _sandwich(R, Ba, T, Br)
        _sandwich(R, Ca, T, Cr)
        # shift by p: [[1, 0], [X, 1]] I [[1, -X], [0, 1]] with X = [p]x gives
        # A_p = A, B_p = B - A X, C_p = C + X B + (X B)^T - X A X.
        # Row r of A X is -(p x A[r])^T; column k of X Y is p x Y[:, k].
        for r in range(3):
            ax = cross(p, (Ar[r, 0], Ar[r, 1], Ar[r, 2]))
            AX[r, 0], AX[r, 1], AX[r, 2] = -ax[0], -ax[1], -ax[2]
        for k in range(3):
            xb = cross(p, (Br[0, k], Br[1, k], Br[2, k]))
            xax = cross(p, (AX[0, k], AX[1, k], AX[2, k]))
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
        al = add(mat_T(R, add(al, cross(aw, p))), get(cl, i))
        aw = add(mat_T(R, aw), get(ca, i))
        a = (uv[i] - dot(get(Ul, i), al) - dot(get(Ua, i), aw)) / Dv[i]
        qdd[i] = a
        aw = (aw[0], aw[1], aw[2] + a)


@njit(cache=True)
def _aba_batch(chain, q, v, tau, qdd):
    ws = aba_workspace(q.shape[1])
    for k in range(q.shape[0]):
        aba_into(chain, q[k], v[k], tau[k], qdd[k], ws)


class CompiledABA:
    """``pinocchio.aba`` for any serial revolute arm, compiled, batched.

    Args:
        model: a Pinocchio model (e.g. ``ArmDynamics(...).model``), read once: a later
            change to the model is not seen.
    """

    def __init__(self, model):
        self.constants = ChainConstants.from_model(model, "the compiled ABA")
        self.n = self.constants.n
        self.chain = self.constants.packed

    def __call__(self, q, v, tau) -> np.ndarray:
        """qdd for q, v, tau of shape (n,) or (M, n) (links only: no spring, no damping)."""
        q, v, tau = (np.ascontiguousarray(x, dtype=float) for x in (q, v, tau))
        single = q.ndim == 1
        q2, v2, t2 = (x.reshape(-1, self.n) for x in (q, v, tau))
        out = np.empty(q2.shape)
        _aba_batch(self.chain, q2, v2, t2, out)
        return out[0] if single else out
