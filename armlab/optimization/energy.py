"""The energy cost (2.13)/(2.20) of an S-curve motion, exact and fast, with its gradient.

E(B) = sum_i sum_{k=0}^{N-1} |tau_i(k) qd_i(k)| dt, with tau = M(q) qdd + C(q, qd) qd
+ G(q) of (2.5): links from the Foundation model (the project's URDF through
Pinocchio, :class:`armlab.models.dynamics.ArmDynamics`) and the S1 spring (2.3)-(2.4)
when the options have one. The seed's model has no friction: when the options enable
joint damping, its torque D qd is *not* folded into E; it is reported separately
(``damping_energy_J`` and ``energy_with_damping_J`` of :meth:`EnergyCost.report`).

Hot path: E comes from one compiled pass over the samples
(:func:`armlab.models.kernels.scurve_energy.scurve_energy`), many trajectories at once
for the batch entry point; the gradient dE/dB is exact (forward-mode tangents of
the compiled RNEA, :class:`armlab.models.kernels.rnea.BatchedRNEA`, along dq/dB_j,
dqd/dB_j, dqdd/dB_j, plus the spring's analytic derivative,
:func:`armlab.models.spring.spring_gravity_term_dq`). |x| is not differentiable at 0;
the gradient uses sign(0) = 0 (a valid subgradient; at k = 0 qd = 0 exactly).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armlab.errors import ArmlabInputError
from armlab.models.arm import load_arm
from armlab.models.dynamics import ArmDynamics
from armlab.models.kernels.rnea import BatchedRNEA
from armlab.models.kernels.scurve_energy import scurve_energy
from armlab.models.kernels.spring import add_spring, spring_site
from armlab.models.options import ModelOptions
from armlab.models.plant import arm_indices, make_arm_plant
from armlab.models.spring import spring_gravity_term, spring_gravity_term_dq
from armlab.optimization.trajectory import (
    DEFAULT_DT,
    DEFAULT_N,
    JOINT_LABELS,
    SCurve,
    check_B,
    sample_times,
    seed_trajectory,
)

#: S1 is the second joint of each arm.
S1 = 1


@dataclass
class EnergyReport:
    """Everything about one motion's energy (see :meth:`EnergyCost.report`)."""

    energy_J: float
    per_joint_J: np.ndarray
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau: np.ndarray
    power: np.ndarray
    damping_torque: np.ndarray
    damping_energy_J: float
    energy_with_damping_J: float
    limit_violations: list
    peaks: dict

    def as_dict(self) -> dict:
        return {
            "energy_J": self.energy_J,
            "per_joint_J": dict(zip(JOINT_LABELS, map(float, self.per_joint_J))),
            "damping_energy_J": self.damping_energy_J,
            "energy_with_damping_J": self.energy_with_damping_J,
            "limit_violations": self.limit_violations,
            **self.peaks,
        }


class EnergyCost:
    """The static map B -> E(B) of (2.20) for one arm and trajectory family.

    Args:
        options: modelling switches (spring, hand, damping, gravity); default the
            Foundation's (seed's 7 links, S1 spring on, no damping).
        trajectory: the S-curve family; default Tables 2.5-2.6
            (:func:`armlab.optimization.trajectory.seed_trajectory`).
        N: number of samples k = 0 ... N-1 (default 800).
        dt: sample time, s (default 0.01).
        arm: ``"right"`` or ``"left"``.
    """

    #: trajectories per pass of the batch entry point
    CHUNK = 8

    def __init__(self, options: ModelOptions | None = None, trajectory: SCurve | None = None,
                 N: int = DEFAULT_N, dt: float = DEFAULT_DT, arm: str = "right"):
        if arm not in ("right", "left"):
            raise ArmlabInputError(f"arm must be 'right' or 'left', got {arm!r}")
        self.options = options or ModelOptions()
        self.trajectory = trajectory or seed_trajectory()
        self.t = sample_times(N, dt)
        self.N, self.dt, self.arm = int(N), float(dt), arm
        self.dynamics = ArmDynamics(arm, self.options)
        self.rnea = BatchedRNEA(self.dynamics.model)
        self._spring, self._site = spring_site(self.dynamics)  # as the kernels take it
        self.effort_limits = self.dynamics.effort_limits
        self.velocity_limits = self.dynamics.velocity_limits
        self.lower, self.upper = self.dynamics.lower, self.dynamics.upper
        self.damping = self.dynamics.damping
        self.evaluations = 0
        self._powers = self._time_powers(self.trajectory.C)

    # -- trajectory samples ----------------------------------------------------
    def _time_powers(self, C):
        """t^C, C t^(C-1), C (C-1) t^(C-2) for C of shape (7,) or (m, 7): (..., 7, N)."""
        C = np.asarray(C, dtype=float)[..., :, None]
        t = self.t
        return t ** C, C * t ** (C - 1.0), C * (C - 1.0) * t ** (C - 2.0)

    def _samples(self, B, powers, derivatives=False):
        """q, qd, qdd (and d/dB) for B of shape (m, 7): arrays (m, 7, N)."""
        tc, tc1, tc2 = powers
        A = self.trajectory.A[:, None]
        Bc = B[:, :, None]
        u = Bc * tc
        ud = Bc * tc1
        udd = Bc * tc2
        T = np.tanh(u)
        s = 1.0 - T * T
        inner = udd - 2.0 * T * ud * ud
        out = [A * T + self.trajectory.D[:, None], A * s * ud, A * s * inner]
        if derivatives:
            ds = -2.0 * s * T * tc
            out += [A * s * tc, A * (ds * ud + s * tc1),
                    A * (ds * inner + s * (tc2 - 2.0 * (s * tc) * ud * ud - 4.0 * T * ud * tc1))]
        return out

    @staticmethod
    def _flat(x):
        """(m, 7, N) -> (m N, 7), samples along axis 0 as the kernel wants them."""
        m, n, N = x.shape
        return np.ascontiguousarray(x.transpose(0, 2, 1)).reshape(m * N, n)

    def _check_batch(self, B, bounded):
        B = np.asarray(B, dtype=float)
        if B.ndim != 2 or B.shape[1] != 7:
            raise ArmlabInputError(f"B batch must have shape (m, 7), got {B.shape}")
        for r in range(B.shape[0]):
            check_B(B[r], f"B[{r}]", bounded=bounded)
        return B

    # -- the map -----------------------------------------------------------------
    def torques(self, B, C=None):
        """tau (m, N, 7) of (2.5) (+ spring) and qd (m, N, 7) for B of shape (m, 7)."""
        powers = self._powers if C is None else self._time_powers(C)
        q, qd, qdd = self._samples(B, powers)
        qf, vf, af = self._flat(q), self._flat(qd), self._flat(qdd)
        tau = self.rnea(qf, vf, af)
        add_spring(self._spring, self._site, qf, tau)
        m = B.shape[0]
        return tau.reshape(m, self.N, 7), vf.reshape(m, self.N, 7)

    def energy_batch(self, B, C=None, bounded: bool = True) -> np.ndarray:
        """E for many trajectories at once: B of shape (m, 7) -> (m,).

        Args:
            B: rates, one row per trajectory.
            C: optional shape exponents, (7,) or (m, 7) (default the trajectory's).
            bounded: reject B outside (2.15)-(2.16).

        Each row's result is bit-for-bit what :meth:`energy` gives for it alone.
        """
        B = self._check_batch(B, bounded)
        if C is not None:
            C = np.broadcast_to(np.asarray(C, dtype=float), B.shape)
            if not np.all(np.isfinite(C)) or np.any(C <= 1):
                raise ArmlabInputError("C must be finite and > 1 in every entry")
        return self.per_joint_batch(B, C).sum(axis=1)

    def per_joint_batch(self, B, C=None) -> np.ndarray:
        """Per-joint energies (m, 7) for checked B (m, 7) by the fused compiled kernel."""
        tr = self.trajectory
        if C is None:
            out = scurve_energy(self.rnea.chain, tr.A, tr.D, B, self._powers,
                                self.dynamics.spring, self._site, self.dt)
        else:
            # rows with their own C: one kernel call per distinct row of powers
            out = np.empty(B.shape)
            for r in range(B.shape[0]):
                out[r] = scurve_energy(self.rnea.chain, tr.A, tr.D, B[r:r + 1],
                                       self._time_powers(C[r]), self.dynamics.spring,
                                       self._site, self.dt)[0]
        self.evaluations += B.shape[0]
        return out

    def energy(self, B, bounded: bool = True) -> float:
        """E(B) of (2.20), J."""
        B = check_B(B, bounded=bounded)
        return float(self.energy_batch(B[None, :], bounded=bounded)[0])

    def _tangents(self, B):
        """Samples, tau (N, 7) and dtau/dB (N, 7 [B_j], 7 [tau_i]) at one B (checked)."""
        q, qd, qdd, dq, dqd, dqdd = self._samples(B[None, :], self._powers, derivatives=True)
        qf, vf, af = self._flat(q), self._flat(qd), self._flat(qdd)
        # tangent j perturbs joint j only
        eye = np.eye(7)
        seeds = [np.ascontiguousarray(x[0].T[:, None, :] * eye[None, :, :])
                 for x in (dq, dqd, dqdd)]
        tau, dtau = self.rnea.with_tangents(qf, vf, af, *seeds)
        add_spring(self._spring, self._site, qf, tau)
        p, s = self.dynamics.spring, self._site
        if p is not None:  # lane s is the only one that moves joint s
            dtau[:, s, s] += spring_gravity_term_dq(qf[:, s], p) * seeds[0][:, s, s]
        return vf, tau, dtau, seeds[1].diagonal(axis1=1, axis2=2)

    def gradient(self, B, bounded: bool = True):
        """(E, dE/dB) at B, exact (forward-mode RNEA tangents + analytic trajectory)."""
        B = check_B(B, bounded=bounded)
        vf, tau, dtau, dqd = self._tangents(B)
        power = tau * vf
        sgn = np.sign(power)
        # dE/dB_j = dt sum_k [ sum_i sgn_i qd_i dtau_i/dB_j + sgn_j tau_j dqd_j/dB_j ]
        g = np.einsum("ki,kji->j", sgn * vf, dtau) + np.einsum("kj,kj->j", sgn * tau, dqd)
        self.evaluations += 1
        return float(self.dt * np.abs(power).sum()), self.dt * g

    def torque_sensitivity(self, B, bounded: bool = True):
        """tau (N, 7) and d tau_i(k) / d B_j as (N, 7 [j], 7 [i]), with the damping torque.

        The damping torque D qd (when the options have it) is included here, since
        it is what the actuators must supply against the effort limits.
        """
        B = check_B(B, bounded=bounded)
        vf, tau, dtau, dqd = self._tangents(B)
        if np.any(self.damping):
            tau = tau + self.damping[None, :] * vf
            idx = np.arange(7)
            dtau[:, idx, idx] += self.damping[None, :] * dqd
        return tau, dtau

    # -- reporting -----------------------------------------------------------
    def report(self, B=None, bounded: bool = True) -> EnergyReport:
        """Energy, per-joint breakdown, torque profiles and limit checks at B."""
        B = self.trajectory.B if B is None else B
        B = check_B(B, bounded=bounded)
        q, qd, qdd = (x[0].T for x in self._samples(B[None, :], self._powers))
        tau, _ = self.torques(B[None, :])
        tau = tau[0]
        power = tau * qd
        per_joint = self.per_joint_batch(B[None, :])[0]  # the same numbers as energy()
        tau_d = self.damping[None, :] * qd
        damping_energy = float(self.dt * np.abs(tau_d * qd).sum())
        with_damping = float(self.dt * np.abs((tau + tau_d) * qd).sum(axis=0).sum())
        actuator = tau + tau_d
        violations = []
        checks = [("effort", np.abs(actuator), self.effort_limits, "N m"),
                  ("velocity", np.abs(qd), self.velocity_limits, "rad/s")]
        for kind, value, limit, unit in checks:
            for i in range(7):
                over = value[:, i] > limit[i]
                if over.any():
                    violations.append({"joint": JOINT_LABELS[i], "kind": kind,
                                       "peak": float(value[:, i].max()),
                                       "limit": float(limit[i]), "unit": unit,
                                       "samples": int(over.sum())})
        for i in range(7):
            out = (q[:, i] < self.lower[i]) | (q[:, i] > self.upper[i])
            if out.any():
                violations.append({"joint": JOINT_LABELS[i], "kind": "position",
                                   "peak": float(np.degrees(q[:, i]).min() if q[:, i].min()
                                                 < self.lower[i] else np.degrees(q[:, i]).max()),
                                   "limit": float(np.degrees(self.lower[i] if q[:, i].min()
                                                             < self.lower[i] else self.upper[i])),
                                   "unit": "deg", "samples": int(out.sum())})
        peaks = {
            "peak_torque_Nm": dict(zip(JOINT_LABELS, np.abs(actuator).max(axis=0).tolist())),
            "peak_velocity_rad_s": dict(zip(JOINT_LABELS, np.abs(qd).max(axis=0).tolist())),
        }
        energy = float(per_joint[None, :].sum(axis=1)[0])
        return EnergyReport(energy, per_joint, self.t.copy(), q, qd, qdd, tau,
                            power, tau_d, damping_energy, with_damping, violations, peaks)

    def describe(self) -> dict:
        return {"N": self.N, "dt_s": self.dt, "t_f_s": self.N * self.dt, "arm": self.arm,
                "model_options": self.options.describe(),
                "trajectory": self.trajectory.describe()}


def drake_energy(B, options: ModelOptions | None = None, trajectory: SCurve | None = None,
                 N: int = DEFAULT_N, dt: float = DEFAULT_DT, arm: str = "right",
                 bounded: bool = True):
    """Reference E(B): a plain loop of MultibodyPlant.CalcInverseDynamics plus the spring.

    The slow, independent path that :class:`EnergyCost` is verified against. Returns
    (E, tau of shape (N, 7)).
    """
    from pydrake.multibody.tree import MultibodyForces


    options = options or ModelOptions()
    trajectory = trajectory or seed_trajectory()
    B = check_B(B, bounded=bounded)
    t = sample_times(N, dt)
    s = trajectory.evaluate(t, B)
    plant = make_arm_plant(arm, options.with_(damping=False))
    ctx = plant.CreateDefaultContext()
    idx = arm_indices(plant, load_arm(arm, options))
    forces = MultibodyForces(plant)
    tau = np.empty((len(t), 7))
    nq = plant.num_positions()
    for k in range(len(t)):
        qk = np.zeros(nq)
        vk = np.zeros(plant.num_velocities())
        ak = np.zeros(plant.num_velocities())
        qk[idx.position_indices] = s["q"][:, k]
        vk[idx.velocity_indices] = s["qd"][:, k]
        ak[idx.velocity_indices] = s["qdd"][:, k]
        plant.SetPositions(ctx, qk)
        plant.SetVelocities(ctx, vk)
        # CalcInverseDynamics leaves out force elements: gravity enters through them
        plant.CalcForceElementsContribution(ctx, forces)
        full = plant.CalcInverseDynamics(ctx, ak, forces)
        tau[k] = full[idx.velocity_indices]
    if options.spring is not None:
        tau[:, S1] += spring_gravity_term(s["q"][S1], options.spring)
    E = float(dt * np.abs(tau * s["qd"].T).sum())
    return E, tau


__all__ = ["EnergyCost", "EnergyReport", "drake_energy"]
