"""What every optimizer reports, and the smoothness metrics of Fig. 2.13's claim."""

from __future__ import annotations

import numpy as np

from armlab.optimization.trajectory import B_MAX, B_MIN, JOINT_LABELS

#: The seed's figures (Sec. 2.5.3, 2.6), printed beside ours.
SEED_FIGURES = {
    "nominal_energy_J": 45.34,
    "es": {"energy_J": 36.527, "saving_pct": 19.44, "wall_s": 137.0},
    "ga": {"energy_J": 36.631, "saving_pct": 19.21, "evaluations": 46400, "wall_s": 2876.0},
    "time_energy": {"gamma": 5.0, "cost_nominal": 76.8108, "cost_optimal": 65.9708,
                    "t_f_s": 4.9087, "energy_J": 41.4273},
}


def optimizer_result(method: str, cost, B, evaluations: int, wall_s: float, seed, **extra) -> dict:
    """The keys every ``armlab energy optimize`` run reports."""
    B = np.asarray(B, dtype=float)
    E = cost.energy(B, bounded=False)
    E0 = cost.energy(cost.trajectory.B)
    within = bool(np.all(B >= B_MIN * (1 - 1e-12)) and np.all(B <= B_MAX * (1 + 1e-12)))
    out = {
        "method": method,
        "B": B.tolist(),
        "B_normalized": (B * 1e4).tolist(),
        "energy_J": E,
        "nominal_energy_J": E0,
        "saving_pct": 100.0 * (E0 - E) / E0,
        "evaluations": int(evaluations),
        "wall_s": float(wall_s),
        "seed": seed,
        "within_bounds": within,
        "at_lower_bound": [JOINT_LABELS[i] for i in range(7) if B[i] <= B_MIN[i] * (1 + 1e-3)],
        "at_upper_bound": [JOINT_LABELS[i] for i in range(7) if B[i] >= B_MAX[i] * (1 - 1e-3)],
        "spring": cost.options.spring is not None,
        "hand": cost.options.hand,
        "seed_figures": SEED_FIGURES,
    }
    out.update(extra)
    return out


def smoothness(cost, B) -> dict:
    """Peak and RMS jerk (analytic, t > 0) and peak torque rate (central differences).

    The jerk of (2.9) is infinite at t = 0 when C < 3 (t^(C-3)); the sample k = 0 is
    left out. The torque rate is d tau/dt of the sampled torques by np.gradient.
    """
    B = np.asarray(B, dtype=float)
    s = cost.trajectory.evaluate(cost.t[1:], B, jerk=True)
    jerk = s["qddd"]
    tau, _ = cost.torques(B[None, :])
    rate = np.gradient(tau[0], cost.dt, axis=0)
    return {
        "peak_jerk_rad_s3": dict(zip(JOINT_LABELS, np.abs(jerk).max(axis=1).tolist())),
        "rms_jerk_rad_s3": dict(zip(JOINT_LABELS, np.sqrt((jerk ** 2).mean(axis=1)).tolist())),
        "peak_torque_rate_Nm_s": dict(zip(JOINT_LABELS, np.abs(rate).max(axis=0).tolist())),
        "max_peak_jerk_rad_s3": float(np.abs(jerk).max()),
        "max_peak_torque_rate_Nm_s": float(np.abs(rate).max()),
    }
