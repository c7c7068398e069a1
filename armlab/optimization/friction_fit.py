"""Friction (and payload) identified from executed motions: the model learns the plant.

The residual of the controller's model on the robot's data,

    r(k) = tau_applied(k) - [M(q) qdd + C(q, qd) qd + G(q)]_model (k),

is, on the plant of :mod:`armlab.models.realistic_plant`, exactly

    r_i = b_i qd_i + c_i tanh(qd_i / v_eps) + [Y_g(q, qd, qdd) delta_pi]_i,

b the damping + viscous friction, c the Coulomb friction (v_eps the plant's smoothing
width, taken as known: the form of the friction law is the modelling assumption), and
delta_pi the 10 inertial parameters a payload adds to the gripper link, through that
link's columns Y_g of the joint-torque regressor (:class:`armlab.models.regressor.ArmRegressor`,
Pinocchio's ``computeJointTorqueRegressor``). All of it is linear in
theta = [b (n), c (n), delta_pi (10)]: plain least squares on the stacked samples
(``numpy.linalg.lstsq``; the minimum-norm solution along the few payload directions
the motions do not excite, which leave the torques, hence the energy, unchanged).

Samples: every ``stride``-th servo period of each motion. The torque held over
[t_k, t_{k+1}) is what changes the velocity over it, so qdd(k) is the forward
difference (qd(k+1) - qd(k)) / T_c of the measured velocity; with velocity noise the
measured qd is first smoothed (Savitzky-Golay, 51 ms, cubic) and qdd taken from the
same filter.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from armlab.errors import ArmlabInputError
from armlab.models.dynamics import ArmDynamics
from armlab.models.regressor import ArmRegressor

#: Savitzky-Golay window (samples at 1 kHz) and order for noisy velocities.
SMOOTH_WINDOW = 51
SMOOTH_ORDER = 3


@dataclass
class FrictionFit:
    """The identified parameters and how well they explain the data.

    Attributes:
        viscous: b per joint, N m s/rad (damping + viscous friction).
        coulomb: c per joint, N m.
        payload_parameters: delta_pi of the gripper link (Pinocchio order).
        payload_joint: the Pinocchio joint index of that link.
        residual_rms_Nm: per joint, RMS of the residual left by the fit.
        unexplained_rms_Nm: per joint, RMS of r itself (before the fit).
        samples: samples used (per joint).
    """

    viscous: np.ndarray
    coulomb: np.ndarray
    payload_parameters: np.ndarray
    payload_joint: int
    residual_rms_Nm: np.ndarray
    unexplained_rms_Nm: np.ndarray
    samples: int
    coulomb_velocity: float

    @property
    def payload_mass_kg(self) -> float:
        return float(self.payload_parameters[0])

    def fitted_dynamics(self, dyn):
        """A copy of ``dyn`` (an ArmDynamics) with delta_pi added to the gripper link."""
        out = ArmDynamics(dyn.arm, dyn.options)
        j = self.payload_joint
        out.model.inertias[j] = out.model.inertias[j] + pin.Inertia.FromDynamicParameters(
            np.asarray(self.payload_parameters, float))
        out.data = out.model.createData()
        return out

    def as_dict(self) -> dict:
        return {"viscous_Nms_rad": self.viscous.tolist(), "coulomb_Nm": self.coulomb.tolist(),
                "payload_mass_kg": self.payload_mass_kg,
                "payload_parameters": self.payload_parameters.tolist(),
                "residual_rms_Nm": self.residual_rms_Nm.tolist(),
                "unexplained_rms_Nm": self.unexplained_rms_Nm.tolist(),
                "samples": self.samples, "coulomb_velocity_rad_s": self.coulomb_velocity}


def _kinematics(log, period, smooth):
    v = np.asarray(log["qd_measured"], float)
    if smooth:
        from scipy.signal import savgol_filter

        if v.shape[0] < SMOOTH_WINDOW:
            raise ArmlabInputError("a motion is too short to smooth its velocities")
        a = savgol_filter(v, SMOOTH_WINDOW, SMOOTH_ORDER, deriv=1, delta=period, axis=0)
        v = savgol_filter(v, SMOOTH_WINDOW, SMOOTH_ORDER, axis=0)
        return np.asarray(log["q"], float)[:-1], v[:-1], a[:-1], np.asarray(log["tau"])[:-1]
    a = np.diff(v, axis=0) / period
    return (np.asarray(log["q"], float)[:-1], v[:-1], a, np.asarray(log["tau"], float)[:-1])


def fit_friction(model_dyn, logs, period: float, coulomb_velocity: float,
                 payload_frame: str | None = None, stride: int = 4,
                 smooth: bool = False) -> FrictionFit:
    """Least squares of the model's residual on [qd, tanh(qd / v_eps), Y_gripper].

    Args:
        model_dyn: the controller's :class:`armlab.models.dynamics.ArmDynamics` (the
            seed's model: links + spring).
        logs: executed motions, each a dict with ``q``, ``qd_measured``, ``tau``
            (applied), one row per servo period (``ExecutedMotion.run(record=True)``).
        period: servo period T_c, s.
        coulomb_velocity: v_eps, rad/s.
        payload_frame: the frame a payload hangs from (default the chain's end
            effector); None columns are kept either way.
        stride: use every stride-th period.
        smooth: smooth noisy velocities first (module docstring).
    """
    if not logs:
        raise ArmlabInputError("the friction fit needs at least one executed motion")
    n = model_dyn.n
    frame = payload_frame or model_dyn.chain.end_effectors[0]
    reg = ArmRegressor(model_dyn.model)
    joint = int(model_dyn.model.frames[model_dyn.model.getFrameId(frame)].parentJoint)
    cols = slice(10 * (joint - 1), 10 * joint)
    rows_b, rows_c, rows_y, res = [], [], [], []
    inv = 1.0 / float(coulomb_velocity)
    for log in logs:
        q, v, a, tau = _kinematics(log, period, smooth)
        for k in range(0, q.shape[0], max(1, int(stride))):
            r = tau[k] - model_dyn.inverse_dynamics(q[k], v[k], a[k])
            rows_y.append(reg.torque(q[k], v[k], a[k])[:, cols])
            rows_b.append(v[k])
            rows_c.append(np.tanh(v[k] * inv))
            res.append(r)
    m = len(res)
    R = np.array(res)                       # (m, n)
    Yg = np.array(rows_y)                   # (m, n, 10)
    Vb, Vc = np.array(rows_b), np.array(rows_c)
    # unknowns [b (n), c (n), dpi (10)]; row (k, i): b_i v_ki + c_i th_ki + Yg_ki . dpi
    A = np.zeros((m * n, 2 * n + 10))
    idx = np.arange(m)
    for i in range(n):
        A[idx * n + i, i] = Vb[:, i]
        A[idx * n + i, n + i] = Vc[:, i]
    A[:, 2 * n:] = Yg.reshape(m * n, 10)
    theta, *_ = np.linalg.lstsq(A, R.reshape(m * n), rcond=None)
    left = (R.reshape(m * n) - A @ theta).reshape(m, n)
    return FrictionFit(theta[:n], theta[n:2 * n], theta[2 * n:], joint,
                       np.sqrt((left ** 2).mean(axis=0)), np.sqrt((R ** 2).mean(axis=0)), m,
                       float(coulomb_velocity))
