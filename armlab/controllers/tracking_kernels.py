"""One executed S-curve motion as one compiled call: law, actuators, plant, energy meter.

Per control period T_c (k = 0 ... K-1, t_k = k T_c), the same sequence as the Drake
diagram of :mod:`armlab.diagrams.executed_motion`:

1. the desired sample of (2.9) at t_k (analytic, as ``SCurve.evaluate``);
2. the measurement: the true q, the true qd plus the k-th velocity noise row; the
   velocity the law reads is that measurement through the drive's low-pass filter
   (:mod:`armlab.controllers.velocity_filter`: ``filter_order`` cascaded stages
   y_k = lam y_{k-1} + (1 - lam) qd_meas(t_k), at rest before t = 0; order 0: no
   filter, the measurement itself);
3. the law of :mod:`armlab.controllers.computed_torque` on the controller's model
   (one RNEA, :func:`armlab.models.kernels.rnea.rnea_into`, plus the S1 spring);
4. the actuators: clamped at the effort limits when saturation is on; the integral
   advanced on the joints within their limits;
5. the meter: E_i += |tau_i qd_meas_i| T_c, the sum (2.13) at the servo rate (and,
   beside it, the same sum with the true qd); the tracking error |q_des - q| at t_k,
   the true one;
6. the plant: ``substeps`` linearly implicit Euler steps under the held torque
   (:func:`armlab.models.kernels.friction_plant.implicit_step_into`).

A state that is not finite or leaves ``speed_bound`` ends the motion (status 1).
"""

from __future__ import annotations

import math

import numpy as np

from armlab.models.kernels.friction_plant import implicit_step_into, plant_workspace
from armlab.models.kernels.rnea import rnea_into, rnea_workspace
from armlab.models.kernels.spring import spring_torque
from armlab.models.numba_cache import njit


@njit(cache=True)
def executed_motion_kernel(ctrl_chain, ctrl_spring, ctrl_site, plant_chain, plant_extra,
                           A, B, C, D, kp, kd, ki, z0, limits, saturate, anti_windup,
                           period, substeps, K, vnoise, filter_pole, filter_order,
                           speed_bound, record,
                           energy, energy_true, max_err, info, log_q, log_v, log_tau, log_vf):
    """Run one motion (module docstring).

    Args:
        ctrl_chain, ctrl_spring, ctrl_site: the controller's model (packed chain,
            spring vector, spring joint).
        plant_chain, plant_extra: the plant's links (payload included) and
            :func:`~armlab.models.kernels.friction_plant.plant_extra`.
        A, B, C, D: the S-curve (n,).
        kp, kd, ki, z0: gains and the initial integral (n,).
        limits: effort limits (n,); saturate: clamp at them; anti_windup: freeze
            the integral of a joint beyond them.
        period, substeps, K: T_c, plant steps per period, periods.
        vnoise: (K, n) velocity noise (rad/s) or (0, n) for none.
        filter_pole, filter_order: lam and the number of first-order stages of the
            velocity filter the law reads through (0: none).
        speed_bound: |qd| beyond which the motion has diverged, rad/s.
        record: fill log_q, log_v (measured, before the filter), log_tau (applied),
            log_vf (the velocity the law read: the filter's output), each (K, n).
        energy, energy_true, max_err: (n,) outputs: the measured energy, the same sum
            with the true qd (what the actuators really delivered), the largest
            |q_des - q|; info (4,): [status, periods done, periods with a
            saturated joint, peak |qd|].
    """
    n = A.shape[0]
    q = D.copy()
    v = np.zeros(n)
    z = z0.copy()
    qd = np.empty(n)
    vd = np.empty(n)
    ad = np.empty(n)
    vm = np.empty(n)
    vc = np.empty(n)
    vf = np.zeros((max(filter_order, 1), n))
    aref = np.empty(n)
    tau = np.empty(n)
    none = np.empty((0, n))
    rws = rnea_workspace(n, 0)
    pws = plant_workspace(n)
    noisy = vnoise.shape[0] > 0
    h = period / substeps
    for i in range(n):
        energy[i] = 0.0
        energy_true[i] = 0.0
        max_err[i] = 0.0
    sat_periods = 0
    peak = 0.0
    status = 0
    done = 0
    for k in range(K):
        t = k * period
        for i in range(n):
            if t > 0.0:
                tc = t ** C[i]
                tc1 = C[i] * t ** (C[i] - 1.0)
                tc2 = C[i] * (C[i] - 1.0) * t ** (C[i] - 2.0)
            else:
                tc = 0.0
                tc1 = 0.0
                tc2 = 0.0
            u = B[i] * tc
            ud = B[i] * tc1
            udd = B[i] * tc2
            T = math.tanh(u)
            s = 1.0 - T * T
            qd[i] = A[i] * T + D[i]
            vd[i] = A[i] * s * ud
            ad[i] = A[i] * s * (udd - 2.0 * T * ud * ud)
            vm[i] = v[i] + vnoise[k, i] if noisy else v[i]
            x = vm[i]
            for j in range(filter_order):
                vf[j, i] = filter_pole * vf[j, i] + (1.0 - filter_pole) * x
                x = vf[j, i]
            vc[i] = x
            aref[i] = ad[i] + kd[i] * (vd[i] - vc[i]) + kp[i] * (qd[i] - q[i]) + ki[i] * z[i]
        rnea_into(ctrl_chain, q, vc, aref, 0, none, none, none, tau, none, rws)
        if ctrl_spring[5] > 0.0:
            tau[ctrl_site] += spring_torque(ctrl_spring, q[ctrl_site])
        over = False
        for i in range(n):
            e = qd[i] - q[i]
            beyond = abs(tau[i]) > limits[i]
            if beyond:
                over = True
                if saturate:
                    tau[i] = limits[i] if tau[i] > 0.0 else -limits[i]
            if not (beyond and anti_windup):
                z[i] += e * period
            energy[i] += abs(tau[i] * vm[i]) * period
            energy_true[i] += abs(tau[i] * v[i]) * period
            if abs(e) > max_err[i]:
                max_err[i] = abs(e)
            if record:
                log_q[k, i] = q[i]
                log_v[k, i] = vm[i]
                log_tau[k, i] = tau[i]
                log_vf[k, i] = vc[i]
        if over:
            sat_periods += 1
        for _ in range(substeps):
            if not implicit_step_into(plant_chain, plant_extra, q, v, tau, h, pws):
                status = 1
                break
        done = k + 1
        for i in range(n):
            if not (abs(v[i]) <= speed_bound) or not math.isfinite(q[i]):
                status = 1
            elif abs(v[i]) > peak:
                peak = abs(v[i])
        if status != 0:
            break
    info[0] = status
    info[1] = done
    info[2] = sat_periods
    info[3] = peak
