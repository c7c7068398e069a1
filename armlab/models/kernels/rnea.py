"""Inverse dynamics tau = M(q) qdd + C(q, qd) qd + G_links(q) of (2.5), with tangents.

The recursive Newton-Euler algorithm (Featherstone, *Rigid Body Dynamics Algorithms*,
2008, Table 5.1) for a serial chain of revolute-z joints (any revolute arm, once
:class:`~armlab.models.kernels.chain.ChainConstants` has canonicalized it), written
once, in :func:`rnea_into`, in forward mode: beside its value a sample carries T
tangent *lanes* (dual numbers), so one pass gives tau and T exact directional
derivatives d tau = dtau/dq dq + dtau/dqd dqd + dtau/dqdd dqdd. With T = 0 the lanes
are empty and, T being a literal 0 in the value kernels, the compiler drops their
code: the value path is the plain RNEA.

Why compiled: the energy cost (2.13) needs tau at N = 800 samples per trajectory and
its gradient d tau / dB too. Profiled on this 2-core machine (``armlab bench
energy``): a Python loop over ``pinocchio.rnea`` costs ~1 ms per trajectory, one call
of ``pinocchio.rneaInParallel`` ~0.7 ms, a loop over ``computeRNEADerivatives``
~3 ms; this kernel ~0.2 ms, and ~1.5 ms with 7 tangents.

Reference: ``pinocchio.rnea`` and ``computeRNEADerivatives``
(:func:`armlab.models.kernels.reference.rnea`, ``rnea_tangents``); equal to
round-off (tests/models/kernels/test_rnea.py), armature included as Pinocchio adds it
(armature * qdd). The S1 spring and joint damping are the caller's
(:func:`armlab.models.kernels.spring.add_spring`).

Each sample is computed on its own, in a fixed order of operations, so a sample's
result does not depend on which other samples share the batch: batching is
bit-for-bit invariant, which makes parallel evaluation deterministic.
"""

from __future__ import annotations

import math

import numpy as np

from armlab.models.kernels.chain import ChainConstants
from armlab.models.kernels.vec3 import (
    add,
    cross,
    get,
    get_lane,
    mat,
    put,
    put_lane,
    rot_z,
    scale,
    to_child,
    to_parent,
)
from armlab.models.numba_cache import njit


@njit(cache=True)
def rnea_workspace(n, T):
    """Work arrays of :func:`rnea_into` for n joints and T tangent lanes."""
    return (np.empty((2, n, 3)),      # force F_i and moment N_i of each link, values
            np.empty((2, n)),         # cos q_i, sin q_i
            np.zeros((5, n, T, 3)),   # lanes of w_i, dw_i, acc_i, F_i, N_i
            np.zeros((2, T, 3)),      # lanes of the force and moment passed down
            np.empty(T, np.int64))    # first joint each lane touches


@njit(cache=True, inline="always")
def rnea_into(chain, q, v, a, T, dq, dv, da, tau, dtau, ws):
    """RNEA at one sample, values and T tangent lanes.

    Args:
        chain: :attr:`ChainConstants.packed`.
        q, v, a: (n,) joint positions, velocities, accelerations.
        T: number of lanes used (0: values only; pass a literal 0 so that the lane
            code is compiled away).
        dq, dv, da: (T, n) lane directions (any shape with T = 0).
        tau: (n,) output, links only (no spring, no damping).
        dtau: (T, n) output, the lanes' directional derivatives of tau.
        ws: :func:`rnea_workspace` (n, >= T).

    A lane stays zero up to the first joint its direction touches, and is skipped
    until then (for the B-gradient of the energy, lane j starts at joint j).
    """
    R0, P, mass, com, inertia, armature, grav = chain
    FN, csn, L, fm, first = ws
    Fs, Ns, cs, sn = FN[0], FN[1], csn[0], csn[1]
    Wt, DWt, ACCt, Ft, Nt = L[0], L[1], L[2], L[3], L[4]
    ft, mt = fm[0], fm[1]
    n = q.shape[0]
    for t in range(T):
        first[t] = n
        for i in range(n):
            if dq[t, i] != 0.0 or dv[t, i] != 0.0 or da[t, i] != 0.0:
                first[t] = i
                break
    # ---- forward pass (base to tip): velocities, accelerations, link forces
    w = (0.0, 0.0, 0.0)
    dw = (0.0, 0.0, 0.0)
    acc = (-grav[0], -grav[1], -grav[2])  # gravity as the base's acceleration
    for i in range(n):
        c = math.cos(q[i])
        s = math.sin(q[i])
        cs[i] = c
        sn[i] = s
        p = get(P, i)
        if i > 0:
            acc_in = add(acc, add(cross(dw, p), cross(w, cross(w, p))))
        else:
            acc_in = acc
        accc = to_child(R0[i], c, s, acc_in)
        wc = to_child(R0[i], c, s, w)
        dwc = to_child(R0[i], c, s, dw)
        vi = v[i]
        cm = get(com, i)
        m = mass[i]
        dw_new = (dwc[0] + wc[1] * vi, dwc[1] - wc[0] * vi, dwc[2] + a[i])
        w_new = (wc[0], wc[1], wc[2] + vi)
        for t in range(T):
            if first[t] > i:
                continue
            qt = dq[t, i]
            vt = dv[t, i]
            at = da[t, i]
            if i > 0 and first[t] < i:
                wpt = get_lane(Wt, i - 1, t)
                dwpt = get_lane(DWt, i - 1, t)
                accpt = get_lane(ACCt, i - 1, t)
                acc_in_t = add(accpt, add(
                    cross(dwpt, p), add(cross(wpt, cross(w, p)), cross(w, cross(wpt, p)))))
                acct = to_child(R0[i], c, s, acc_in_t)
                wct = to_child(R0[i], c, s, wpt)
                dwct = to_child(R0[i], c, s, dwpt)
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
            put_lane(Wt, i, t, wt)
            put_lane(DWt, i, t, dwt)
            put_lane(ACCt, i, t, acct)
            lct = add(acct, add(cross(dwt, cm), add(
                cross(wt, cross(w_new, cm)), cross(w_new, cross(wt, cm)))))
            Fti = scale(m, lct)
            Iw = mat(inertia[i], w_new)
            Iwt = mat(inertia[i], wt)
            Nti = add(mat(inertia[i], dwt), add(cross(wt, Iw), cross(w_new, Iwt)))
            Nti = add(Nti, cross(cm, Fti))
            put_lane(Ft, i, t, Fti)
            put_lane(Nt, i, t, Nti)
        acc = accc
        w = w_new
        dw = dw_new
        lc = add(acc, add(cross(dw, cm), cross(w, cross(w, cm))))
        F = scale(m, lc)
        Nb = add(mat(inertia[i], dw), cross(w, mat(inertia[i], w)))
        Nb = add(Nb, cross(cm, F))
        put(Fs, i, F)
        put(Ns, i, Nb)
    # ---- backward pass (tip to base): forces passed down, joint torques
    f = get(Fs, n - 1)
    mo = get(Ns, n - 1)
    tau[n - 1] = mo[2]
    for t in range(T):
        for e in range(3):
            if first[t] <= n - 1:
                ft[t, e] = Ft[n - 1, t, e]
                mt[t, e] = Nt[n - 1, t, e]
            else:
                ft[t, e] = 0.0
                mt[t, e] = 0.0
        dtau[t, n - 1] = mt[t, 2]
    for i in range(n - 2, -1, -1):
        j = i + 1
        c = cs[j]
        s = sn[j]
        pj = get(P, j)
        yf = rot_z(c, s, f)
        ym = rot_z(c, s, mo)
        Rf = mat(R0[j], yf)
        Rn = mat(R0[j], ym)
        for t in range(T):
            # d/dq of R0 Rz(q) x = R0 (z x Rz x) qt
            qt = dq[t, j]
            Rft = add(to_parent(R0[j], c, s, (ft[t, 0], ft[t, 1], ft[t, 2])),
                      mat(R0[j], (-qt * yf[1], qt * yf[0], 0.0)))
            Rnt = add(to_parent(R0[j], c, s, (mt[t, 0], mt[t, 1], mt[t, 2])),
                      mat(R0[j], (-qt * ym[1], qt * ym[0], 0.0)))
            if first[t] <= i:
                fi = get_lane(Ft, i, t)
                ni = get_lane(Nt, i, t)
            else:
                fi = (0.0, 0.0, 0.0)
                ni = (0.0, 0.0, 0.0)
            nf = add(fi, Rft)
            nm = add(ni, add(Rnt, cross(pj, Rft)))
            for e in range(3):
                ft[t, e] = nf[e]
                mt[t, e] = nm[e]
            dtau[t, i] = nm[2]
        f = add(get(Fs, i), Rf)
        mo = add(get(Ns, i), add(Rn, cross(pj, Rf)))
        tau[i] = mo[2]
    # rotor inertia, as Pinocchio adds it: armature_i * qdd_i
    for i in range(n):
        if armature[i] != 0.0:
            tau[i] += armature[i] * a[i]
            for t in range(T):
                dtau[t, i] += armature[i] * da[t, i]


@njit(cache=True)
def _values(chain, q, v, a, tau):
    n = q.shape[1]
    ws = rnea_workspace(n, 0)
    none = np.empty((0, n))
    for k in range(q.shape[0]):
        rnea_into(chain, q[k], v[k], a[k], 0, none, none, none, tau[k], none, ws)


@njit(cache=True)
def _with_tangents(chain, q, v, a, dq, dv, da, tau, dtau):
    T = dq.shape[1]
    ws = rnea_workspace(q.shape[1], T)
    for k in range(q.shape[0]):
        rnea_into(chain, q[k], v[k], a[k], T, dq[k], dv[k], da[k], tau[k], dtau[k], ws)


class BatchedRNEA:
    """``pinocchio.rnea`` (and its tangents) for any serial revolute arm, compiled,
    batched over samples.

    Args:
        model: a Pinocchio model (e.g. ``ArmDynamics(...).model``), read once: a later
            change to the model is not seen.
    """

    def __init__(self, model):
        self.constants = ChainConstants.from_model(model, "the compiled RNEA")
        self.n = self.constants.n
        self.chain = self.constants.packed

    def __call__(self, q, v, a) -> np.ndarray:
        """tau of shape (M, n) for q, v, a of shape (M, n) (samples along axis 0)."""
        q, v, a = (np.ascontiguousarray(x, dtype=float) for x in (q, v, a))
        tau = np.empty((q.shape[0], self.n))
        _values(self.chain, q, v, a, tau)
        return tau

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
        _with_tangents(self.chain, q, v, a, dq, dv, da, tau, dtau)
        return tau, dtau
