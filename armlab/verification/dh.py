"""Table 2.1 (DH parameters) against the URDF model's forward kinematics.

Standard DH of [93]: A_i = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i), with
theta_i = q_i + delta_i. The base frame is the S0 joint's frame on the arm mount
(z along the S0 axis), the end frame the hand flange (``<arm>_hand``), which DH frame 7
reaches: d7 = 0.2295 m = 0.115975 m (W2 offset) + 0.11355 m (hand).

:func:`dh_report` answers two questions over random configurations:

1. Which joint offsets delta does the printed table need to reproduce the plant's
   hand position, and what position error is left with them (rounding of d)?
2. Which (d, a, delta) reproduce the plant *exactly* (least squares on hand pose,
   starting from the printed table)? Those are the model's DH parameters; the
   difference from the printed ones is a discrepancy to report.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
from pydrake.math import RigidTransform
from scipy.optimize import least_squares

from armlab.models.baxter_urdf import arm_joint_names, check_arm
from armlab.models.options import ModelOptions
from armlab.models.plant import make_arm_plant

SEED_TABLES = Path(__file__).resolve().parent / "seed_tables.json"


def _angle(text) -> float:
    text = str(text).replace(" ", "")
    table = {"0": 0.0, "pi/2": math.pi / 2, "-pi/2": -math.pi / 2}
    return table[text]


def printed_dh() -> np.ndarray:
    """Table 2.1 as printed: rows (d, a, alpha, theta0)."""
    rows = json.loads(SEED_TABLES.read_text())["table_2_1_dh"]["rows"]
    return np.array([[r[1], r[2], _angle(r[3]), float(r[4])] for r in rows])


def dh_fk(q, d, a, alpha, delta) -> np.ndarray:
    """4x4 pose of DH frame 7 in frame 0."""
    T = np.eye(4)
    for qi, di, ai, al, de in zip(q, d, a, alpha, delta):
        th = qi + de
        ct, st, ca, sa = math.cos(th), math.sin(th), math.cos(al), math.sin(al)
        T = T @ np.array([[ct, -st * ca, st * sa, ai * ct],
                          [st, ct * ca, -ct * sa, ai * st],
                          [0.0, sa, ca, di],
                          [0.0, 0.0, 0.0, 1.0]])
    return T


class _PlantFK:
    def __init__(self, arm: str):
        self.plant = make_arm_plant(arm, ModelOptions(spring=None))
        self.context = self.plant.CreateDefaultContext()
        self.base = self.plant.GetJointByName(f"{arm}_s0").frame_on_parent()
        self.hand = self.plant.GetFrameByName(f"{arm}_hand")
        names = arm_joint_names(arm)
        self.lower = self.plant.GetPositionLowerLimits()
        self.upper = self.plant.GetPositionUpperLimits()
        assert [self.plant.GetJointByName(n).position_start() for n in names] == list(range(7))

    def pose(self, q) -> RigidTransform:
        self.plant.SetPositions(self.context, q)
        return self.plant.CalcRelativeTransform(self.context, self.base, self.hand)


def dh_report(arm: str = "right", samples: int = 200, seed: int = 0) -> dict:
    """Compare Table 2.1 with the plant; see the module docstring."""
    check_arm(arm)
    fk = _PlantFK(arm)
    rng = np.random.default_rng(seed)
    qs = rng.uniform(fk.lower, fk.upper, size=(samples, 7))
    poses = [fk.pose(q) for q in qs]
    P = np.array([X.translation() for X in poses])
    R = np.array([X.rotation().matrix() for X in poses])
    table = printed_dh()
    d0, a0, alpha = table[:, 0], table[:, 1], table[:, 2]

    def pos_residual(delta6):
        delta = np.append(delta6, 0.0)  # delta7 cannot move the hand's origin
        return np.concatenate([dh_fk(q, d0, a0, alpha, delta)[:3, 3] - p
                               for q, p in zip(qs[:40], P[:40])])

    best = None
    for start in np.array(np.meshgrid(*[[0.0, math.pi / 2]] * 2)).reshape(2, -1).T:
        guess = np.zeros(6)
        guess[1], guess[3] = start
        sol = least_squares(pos_residual, guess, xtol=1e-14, ftol=1e-14, gtol=1e-14)
        if best is None or sol.cost < best.cost:
            best = sol
    fitted = np.append(best.x, 0.0)
    # offsets are structural: round to the nearest multiple of pi/2 before reporting
    offsets = np.round(fitted / (math.pi / 2)) * (math.pi / 2)
    # delta7 from orientation: DH frame 7 vs the hand frame about their common z
    T7 = dh_fk(qs[0], d0, a0, alpha, offsets)
    Rrel = T7[:3, :3].T @ R[0]
    offsets[6] = round(math.atan2(-Rrel[0, 1], Rrel[0, 0]) / (math.pi / 2)) * (math.pi / 2)
    offsets = np.where(np.abs(offsets) < 1e-12, 0.0, offsets) + 0.0
    err = [np.linalg.norm(dh_fk(q, d0, a0, alpha, offsets)[:3, 3] - p) for q, p in zip(qs, P)]
    rot_err = [np.linalg.norm(dh_fk(q, d0, a0, alpha, offsets)[:3, :3] - Rm, 2)
               for q, Rm in zip(qs, R)]

    def full_residual(x):
        d, a = x[:7], x[7:]
        out = []
        for q, p, Rm in zip(qs[:60], P[:60], R[:60]):
            T = dh_fk(q, d, a, alpha, offsets)
            out.append(T[:3, 3] - p)
            out.append(0.1 * (T[:3, :3] - Rm).ravel())
        return np.concatenate(out)

    sol = least_squares(full_residual, np.concatenate([d0, a0]), xtol=1e-15, ftol=1e-15,
                        gtol=1e-15)
    d_model, a_model = sol.x[:7], sol.x[7:]
    model_err = max(np.linalg.norm(dh_fk(q, d_model, a_model, alpha, offsets)[:3, 3] - p)
                    for q, p in zip(qs, P))
    return {
        "samples": samples,
        "dh_joint_offsets_rad": offsets.tolist(),
        "dh_max_position_err_m": float(max(err)),
        "dh_max_rotation_err": float(max(rot_err)),
        "dh_model_d_m": d_model.tolist(),
        "dh_model_a_m": a_model.tolist(),
        "dh_model_max_position_err_m": float(model_err),
        "dh_printed_d_m": d0.tolist(),
        "dh_printed_a_m": a0.tolist(),
    }
