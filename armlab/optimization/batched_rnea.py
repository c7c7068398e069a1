"""Inverse dynamics tau = M(q) qdd + C(q, qd) qd + G_links(q) of (2.5), batched over samples.

The energy cost (2.13) needs tau at N = 800 samples per trajectory and its gradient
needs d tau / dB too. Profiled on this 2-core machine (``armlab bench energy``): a
Python loop over ``pinocchio.rnea`` costs ~3 ms per trajectory, one call of
``pinocchio.rneaInParallel`` over the 800 samples ~1.2 ms, a loop over
``computeRNEADerivatives`` ~6 ms, and a NumPy-vectorized RNEA over the samples
~4 ms (12 ms with 7 tangents) because of NumPy's per-operation overhead on 3-vectors.
None meets 1.5 ms / 5 ms, so the recursive Newton-Euler algorithm runs here as one
Numba-compiled loop over the samples, in forward mode: each sample carries its value
and T tangents (dual numbers), so one pass gives tau and T exact directional
derivatives (for the B-gradient, tangent j perturbs joint j only).

Model source: every constant (joint placements, axes, masses, centres of mass,
inertias, gravity) is read from the Pinocchio model that
:class:`armlab.models.dynamics.ArmDynamics` builds from the project's URDF; nothing
is copied by hand. The S1 spring and joint damping are added by the caller
(:mod:`armlab.optimization.energy`). The result equals ``pinocchio.rnea`` /
``computeRNEADerivatives`` and Drake's ``CalcInverseDynamics`` to round-off
(tests/optimization/test_batched_rnea.py, test_energy.py).

Each sample is computed on its own, in a fixed order of operations, so a sample's
result does not depend on which other samples share the batch: batching is
bit-for-bit invariant, which makes parallel evaluation deterministic.
"""

from __future__ import annotations

import math

import numpy as np
from armlab.models.numba_cache import njit

from armlab.errors import ArmlabInputError
from armlab.models.compiled import (
    ChainConstants,
    spring_torque,
    spring_vector,
    v_add,
    v_cross,
    v_mat,
    v_scale,
    v_to_child,
    v_to_parent,
)


@njit(cache=True, inline="always")
def _rnea_one(R0, P, mass, com, inertia, grav, q, v, a, Fs, Ns, cs, sn, tau):
    """RNEA at one sample: q, v, a, tau are 1-D (n,); Fs, Ns, cs, sn are work arrays."""
    n = q.shape[0]
    w = (0.0, 0.0, 0.0)
    dw = (0.0, 0.0, 0.0)
    acc = (-grav[0], -grav[1], -grav[2])
    for i in range(n):
        c = math.cos(q[i])
        s = math.sin(q[i])
        cs[i] = c
        sn[i] = s
        p = (P[i, 0], P[i, 1], P[i, 2])
        if i > 0:
            acc = v_add(acc, v_add(v_cross(dw, p), v_cross(w, v_cross(w, p))))
        acc = v_to_child(R0[i], c, s, acc)
        wc = v_to_child(R0[i], c, s, w)
        dwc = v_to_child(R0[i], c, s, dw)
        vi = v[i]
        dw = (dwc[0] + wc[1] * vi, dwc[1] - wc[0] * vi, dwc[2] + a[i])
        w = (wc[0], wc[1], wc[2] + vi)
        cm = (com[i, 0], com[i, 1], com[i, 2])
        lc = v_add(acc, v_add(v_cross(dw, cm), v_cross(w, v_cross(w, cm))))
        m = mass[i]
        F = (m * lc[0], m * lc[1], m * lc[2])
        Iw = v_mat(inertia[i], w)
        Nb = v_add(v_mat(inertia[i], dw), v_cross(w, Iw))
        Nb = v_add(Nb, v_cross(cm, F))
        Fs[i, 0], Fs[i, 1], Fs[i, 2] = F
        Ns[i, 0], Ns[i, 1], Ns[i, 2] = Nb
    f = (Fs[n - 1, 0], Fs[n - 1, 1], Fs[n - 1, 2])
    mo = (Ns[n - 1, 0], Ns[n - 1, 1], Ns[n - 1, 2])
    tau[n - 1] = mo[2]
    for i in range(n - 2, -1, -1):
        j = i + 1
        Rf = v_to_parent(R0[j], cs[j], sn[j], f)
        Rn = v_to_parent(R0[j], cs[j], sn[j], mo)
        pj = (P[j, 0], P[j, 1], P[j, 2])
        f = (Fs[i, 0] + Rf[0], Fs[i, 1] + Rf[1], Fs[i, 2] + Rf[2])
        mo = v_add((Ns[i, 0], Ns[i, 1], Ns[i, 2]), v_add(Rn, v_cross(pj, Rf)))
        tau[i] = mo[2]


@njit(cache=True)
def _rnea_value_kernel(R0, P, mass, com, inertia, grav, q, v, a, tau):
    M, n = q.shape
    Fs = np.empty((n, 3))
    Ns = np.empty((n, 3))
    cs = np.empty(n)
    sn = np.empty(n)
    for k in range(M):
        _rnea_one(R0, P, mass, com, inertia, grav, q[k], v[k], a[k], Fs, Ns, cs, sn, tau[k])


@njit(cache=True)
def _energy_kernel(R0, P, mass, com, inertia, grav, A, D, B, tc, tc1, tc2, spring, s1,
                   dt, per_joint):
    """Energy (2.20) of m S-curve motions, fused: samples, RNEA, spring and |tau qd| sum.

    A, D: (n,) amplitude and offset; B: (m, n) rates; tc, tc1, tc2: (n, N) powers
    t^C, C t^(C-1), C (C-1) t^(C-2); spring: [k_eq, x0, a, b, psi_sign, on];
    s1: index of the S1 joint. per_joint (m, n) receives sum_k |tau_i qd_i| dt.
    """
    m, n = B.shape
    N = tc.shape[1]
    Fs = np.empty((n, 3))
    Ns = np.empty((n, 3))
    cs = np.empty(n)
    sn = np.empty(n)
    q = np.empty(n)
    v = np.empty(n)
    a = np.empty(n)
    tau = np.empty(n)
    acc = np.empty(n)
    for r in range(m):
        for i in range(n):
            acc[i] = 0.0
        for k in range(N):
            for i in range(n):
                Bi = B[r, i]
                u = Bi * tc[i, k]
                ud = Bi * tc1[i, k]
                udd = Bi * tc2[i, k]
                T = math.tanh(u)
                s = 1.0 - T * T
                q[i] = A[i] * T + D[i]
                v[i] = A[i] * s * ud
                a[i] = A[i] * s * (udd - 2.0 * T * ud * ud)
            _rnea_one(R0, P, mass, com, inertia, grav, q, v, a, Fs, Ns, cs, sn, tau)
            if spring[5] > 0.0:
                tau[s1] += spring_torque(spring, q[s1])
            for i in range(n):
                acc[i] += abs(tau[i] * v[i])
        for i in range(n):
            per_joint[r, i] = dt * acc[i]


@njit(cache=True, inline="always")
def _ld(A, i, t):
    return (A[i, t, 0], A[i, t, 1], A[i, t, 2])


@njit(cache=True, inline="always")
def _st(A, i, t, x):
    A[i, t, 0] = x[0]
    A[i, t, 1] = x[1]
    A[i, t, 2] = x[2]


@njit(cache=True)
def _rnea_tangent_kernel(R0, P, mass, com, inertia, grav, q, v, a, dq, dv, da, tau, dtau):
    """Value and T tangents; tuples for 3-vectors, tangents skipped while still zero."""
    M, n = q.shape
    T = dq.shape[1]
    Fs = np.empty((n, 3))
    Ns = np.empty((n, 3))
    cs = np.empty(n)
    sn = np.empty(n)
    Wt = np.zeros((n, T, 3))   # tangents
    DWt = np.zeros((n, T, 3))
    ACCt = np.zeros((n, T, 3))
    Ft = np.zeros((n, T, 3))
    Nt = np.zeros((n, T, 3))
    ft = np.zeros((T, 3))
    mt = np.zeros((T, 3))
    first = np.empty(T, dtype=np.int64)   # first joint a tangent touches
    for k in range(M):
        for t in range(T):
            first[t] = n
            for i in range(n):
                if dq[k, t, i] != 0.0 or dv[k, t, i] != 0.0 or da[k, t, i] != 0.0:
                    first[t] = i
                    break
        # ---- forward pass: values
        w = (0.0, 0.0, 0.0)
        dw = (0.0, 0.0, 0.0)
        acc = (-grav[0], -grav[1], -grav[2])
        for i in range(n):
            c = math.cos(q[k, i])
            s = math.sin(q[k, i])
            cs[i] = c
            sn[i] = s
            p = (P[i, 0], P[i, 1], P[i, 2])
            if i > 0:
                acc_in = v_add(acc, v_add(v_cross(dw, p), v_cross(w, v_cross(w, p))))
            else:
                acc_in = acc
            accc = v_to_child(R0[i], c, s, acc_in)
            wc = v_to_child(R0[i], c, s, w)
            dwc = v_to_child(R0[i], c, s, dw)
            vi = v[k, i]
            cm = (com[i, 0], com[i, 1], com[i, 2])
            m = mass[i]
            dw_new = (dwc[0] + wc[1] * vi, dwc[1] - wc[0] * vi, dwc[2] + a[k, i])
            w_new = (wc[0], wc[1], wc[2] + vi)
            # ---- tangents of this joint's quantities
            for t in range(T):
                if first[t] > i:
                    continue
                qt = dq[k, t, i]
                vt = dv[k, t, i]
                at = da[k, t, i]
                if i > 0 and first[t] < i:
                    wpt = _ld(Wt, i - 1, t)
                    dwpt = _ld(DWt, i - 1, t)
                    accpt = _ld(ACCt, i - 1, t)
                    acc_in_t = v_add(accpt, v_add(
                        v_cross(dwpt, p),
                        v_add(v_cross(wpt, v_cross(w, p)), v_cross(w, v_cross(wpt, p)))))
                    acct = v_to_child(R0[i], c, s, acc_in_t)
                    wct = v_to_child(R0[i], c, s, wpt)
                    dwct = v_to_child(R0[i], c, s, dwpt)
                else:
                    acct = (0.0, 0.0, 0.0)
                    wct = (0.0, 0.0, 0.0)
                    dwct = (0.0, 0.0, 0.0)
                # d/dq of Rz(q)^T x' = (x'_1, -x'_0, 0) qt
                acct = (acct[0] + qt * accc[1], acct[1] - qt * accc[0], acct[2])
                wct = (wct[0] + qt * wc[1], wct[1] - qt * wc[0], wct[2])
                dwct = (dwct[0] + qt * dwc[1], dwct[1] - qt * dwc[0], dwct[2])
                dwt = (dwct[0] + wct[1] * vi + wc[1] * vt,
                       dwct[1] - wct[0] * vi - wc[0] * vt, dwct[2] + at)
                wt = (wct[0], wct[1], wct[2] + vt)
                _st(Wt, i, t, wt)
                _st(DWt, i, t, dwt)
                _st(ACCt, i, t, acct)
                lct = v_add(acct, v_add(v_cross(dwt, cm), v_add(
                    v_cross(wt, v_cross(w_new, cm)), v_cross(w_new, v_cross(wt, cm)))))
                Fti = v_scale(m, lct)
                Iw = v_mat(inertia[i], w_new)
                Iwt = v_mat(inertia[i], wt)
                Nti = v_add(v_mat(inertia[i], dwt),
                             v_add(v_cross(wt, Iw), v_cross(w_new, Iwt)))
                Nti = v_add(Nti, v_cross(cm, Fti))
                _st(Ft, i, t, Fti)
                _st(Nt, i, t, Nti)
            acc = accc
            w = w_new
            dw = dw_new
            lc = v_add(acc, v_add(v_cross(dw, cm), v_cross(w, v_cross(w, cm))))
            F = v_scale(m, lc)
            Nb = v_add(v_mat(inertia[i], dw), v_cross(w, v_mat(inertia[i], w)))
            Nb = v_add(Nb, v_cross(cm, F))
            Fs[i, 0], Fs[i, 1], Fs[i, 2] = F
            Ns[i, 0], Ns[i, 1], Ns[i, 2] = Nb
        # ---- backward pass
        f = (Fs[n - 1, 0], Fs[n - 1, 1], Fs[n - 1, 2])
        mo = (Ns[n - 1, 0], Ns[n - 1, 1], Ns[n - 1, 2])
        tau[k, n - 1] = mo[2]
        for t in range(T):
            if first[t] <= n - 1:
                for e in range(3):
                    ft[t, e] = Ft[n - 1, t, e]
                    mt[t, e] = Nt[n - 1, t, e]
            else:
                for e in range(3):
                    ft[t, e] = 0.0
                    mt[t, e] = 0.0
            dtau[k, t, n - 1] = mt[t, 2]
        for i in range(n - 2, -1, -1):
            j = i + 1
            c = cs[j]
            s = sn[j]
            pj = (P[j, 0], P[j, 1], P[j, 2])
            # Rz(q) x value and its q-derivative R0 (z x Rz x)
            yf = (c * f[0] - s * f[1], s * f[0] + c * f[1], f[2])
            ym = (c * mo[0] - s * mo[1], s * mo[0] + c * mo[1], mo[2])
            Rf = v_mat(R0[j], yf)
            Rn = v_mat(R0[j], ym)
            for t in range(T):
                qt = dq[k, t, j]
                fct = (ft[t, 0], ft[t, 1], ft[t, 2])
                mct = (mt[t, 0], mt[t, 1], mt[t, 2])
                Rft = v_add(v_to_parent(R0[j], c, s, fct),
                             v_mat(R0[j], (-qt * yf[1], qt * yf[0], 0.0)))
                Rnt = v_add(v_to_parent(R0[j], c, s, mct),
                             v_mat(R0[j], (-qt * ym[1], qt * ym[0], 0.0)))
                if first[t] <= i:
                    fi = _ld(Ft, i, t)
                    ni = _ld(Nt, i, t)
                else:
                    fi = (0.0, 0.0, 0.0)
                    ni = (0.0, 0.0, 0.0)
                nf = v_add(fi, Rft)
                nm = v_add(ni, v_add(Rnt, v_cross(pj, Rft)))
                for e in range(3):
                    ft[t, e] = nf[e]
                    mt[t, e] = nm[e]
                dtau[k, t, i] = nm[2]
            f = (Fs[i, 0] + Rf[0], Fs[i, 1] + Rf[1], Fs[i, 2] + Rf[2])
            mo = v_add((Ns[i, 0], Ns[i, 1], Ns[i, 2]), v_add(Rn, v_cross(pj, Rf)))
            tau[k, i] = mo[2]


class BatchedRNEA:
    """RNEA for a serial chain of revolute-z joints (Baxter's arm), batched, with tangents.

    Args:
        model: a Pinocchio model (e.g. ``ArmDynamics(...).model``) of a serial chain
            whose joints are all ``JointModelRZ``, in armlab's joint order.
    """

    def __init__(self, model):
        c = ChainConstants.from_model(model, "BatchedRNEA")
        if np.any(c.armature != 0.0):
            # pinocchio.rnea adds armature * qdd; these kernels do not
            raise ArmlabInputError(f"BatchedRNEA does not model rotor armature, got "
                                   f"{c.armature.tolist()}")
        self.n = c.n
        self.R0, self.P, self.mass, self.com = c.R0, c.P, c.mass, c.com
        self.inertia, self.gravity = c.inertia, c.gravity

    def __call__(self, q, v, a):
        """tau of shape (M, n) for q, v, a of shape (M, n) (samples along axis 0)."""
        q, v, a = (np.ascontiguousarray(x, dtype=float) for x in (q, v, a))
        M = q.shape[0]
        tau = np.empty((M, self.n))
        _rnea_value_kernel(self.R0, self.P, self.mass, self.com, self.inertia,
                           self.gravity, q, v, a, tau)
        return tau

    def energy(self, A, D, B, powers, spring, s1, dt):
        """Per-joint energy (m, n) of S-curve motions, by the fused kernel.

        Args:
            A, D: (n,) S-curve amplitude and offset, rad.
            B: (m, n) rates.
            powers: (t^C, C t^(C-1), C (C-1) t^(C-2)), each (n, N).
            spring: S1SpringParams or None; s1: index of the S1 joint; dt: s.
        """
        B = np.ascontiguousarray(B, dtype=float)
        sp = spring_vector(spring)
        out = np.empty(B.shape)
        tc, tc1, tc2 = (np.ascontiguousarray(x, dtype=float) for x in powers)
        _energy_kernel(self.R0, self.P, self.mass, self.com, self.inertia, self.gravity,
                       np.ascontiguousarray(A, dtype=float), np.ascontiguousarray(D, dtype=float),
                       B, tc, tc1, tc2, sp, int(s1), float(dt), out)
        return out

    def with_tangents(self, q, v, a, dq, dv, da):
        """tau (M, n) and its directional derivatives (M, T, n).

        Args:
            q, v, a: (M, n) samples.
            dq, dv, da: (M, T, n) tangent directions of q, v, a for each sample.
        """
        q, v, a = (np.ascontiguousarray(x, dtype=float) for x in (q, v, a))
        dq, dv, da = (np.ascontiguousarray(x, dtype=float) for x in (dq, dv, da))
        M, T = dq.shape[0], dq.shape[1]
        tau = np.empty((M, self.n))
        dtau = np.empty((M, T, self.n))
        _rnea_tangent_kernel(self.R0, self.P, self.mass, self.com, self.inertia,
                             self.gravity, q, v, a, dq, dv, da, tau, dtau)
        return tau, dtau
