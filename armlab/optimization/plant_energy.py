"""The energy (2.13) with friction, damping and payload in the model: the plant's E(B).

E(B) = sum_k sum_i |(tau_i(k) + L_i(qd_i(k))) qd_i(k)| dt along the S-curve, tau of
(2.5) on a model whose gripper link may carry a payload, and the joint losses
L(qd) = b qd + c tanh(qd / v_eps) (b: damping + viscous friction). Two uses:

* the **oracle**: the model of the very plant the executed motion runs on
  (:meth:`FrictionAwareEnergyCost.of_plant`: its URDF damping, friction and
  payload, which only the simulation knows). With perfect tracking the robot would
  measure exactly this E; SNOPT on it (:func:`armlab.optimization.nlp.solve_nlp`,
  exact gradients) is the plant's true optimum, checked against the executed energy
  of its B;
* the **fitted model**: the same form with parameters identified from executed
  motions (:mod:`armlab.optimization.friction_fit`).

The links, spring, sampling and gradient are :class:`armlab.optimization.energy.EnergyCost`'s
(forward-mode RNEA tangents); the losses are diagonal in qd, so their share of
dtau_i/dB_j is L_i'(qd_i) dqd_i/dB_i on i = j only. :meth:`torques` returns the
actuator torque tau + L (what the plant needs), so the report, the smoothness and the
effort-limit checks of the base class see the losses too.
"""

from __future__ import annotations

import numpy as np

from armlab.errors import ArmlabInputError
from armlab.models.kernels.rnea import BatchedRNEA
from armlab.models.kernels.spring import spring_site
from armlab.optimization.energy import EnergyCost
from armlab.optimization.trajectory import DEFAULT_DT, DEFAULT_N, SCurve
from armlab.validation import as_vector


class FrictionAwareEnergyCost(EnergyCost):
    """E(B) of a model with joint losses and (optionally) a payload (module docstring).

    Args:
        dyn: the model's :class:`armlab.models.dynamics.ArmDynamics` (its Pinocchio
            inertias are read as they are: a payload already merged into the gripper
            link is seen); its own damping field is ignored (use ``viscous``).
        viscous: b per joint (or one value), N m s/rad: damping + viscous friction.
        coulomb: c per joint (or one value), N m.
        coulomb_velocity: v_eps, rad/s.
        trajectory, N, dt: as :class:`EnergyCost`.
    """

    def __init__(self, dyn, viscous, coulomb, coulomb_velocity: float,
                 trajectory: SCurve | None = None, N: int = DEFAULT_N, dt: float = DEFAULT_DT):
        super().__init__(dyn.options.with_(damping=False), trajectory, N, dt, dyn.arm)
        n = self.dynamics.n
        self.viscous = self._per_joint("viscous", viscous, n)
        self.coulomb = self._per_joint("Coulomb", coulomb, n)
        if not np.isfinite(coulomb_velocity) or coulomb_velocity <= 0:
            raise ArmlabInputError(f"Coulomb velocity scale must be > 0, got {coulomb_velocity!r}")
        self.inv_eps = 1.0 / float(coulomb_velocity)
        self.coulomb_velocity = float(coulomb_velocity)
        # the links (and payload) of the given model, not the seed's
        self.dynamics = dyn
        self.rnea = BatchedRNEA(dyn.model)
        self._spring, self._site = spring_site(dyn)
        self.damping = np.zeros(n)  # the losses are in torques(), not added again

    @staticmethod
    def _per_joint(name, value, n):
        arr = np.full(n, float(value)) if np.ndim(value) == 0 else as_vector(name, value, n)
        if not np.all(np.isfinite(arr)):
            raise ArmlabInputError(f"{name} friction must be finite, got {value!r}")
        return arr

    @classmethod
    def of_plant(cls, plant, trajectory: SCurve | None = None, N: int = DEFAULT_N,
                 dt: float = DEFAULT_DT) -> "FrictionAwareEnergyCost":
        """The oracle: the model of :class:`armlab.models.realistic_plant.PlantModel`."""
        return cls(plant.dyn, plant.damping + plant.viscous, plant.coulomb,
                   plant.config.coulomb_velocity, trajectory, N, dt)

    def losses(self, v):
        """L(qd) and dL/dqd (diagonal), joints last."""
        th = np.tanh(v * self.inv_eps)
        return (self.viscous * v + self.coulomb * th,
                self.viscous + self.coulomb * (1.0 - th * th) * self.inv_eps)

    def torques(self, B, C=None):
        """Actuator torques tau + L(qd) (m, N, 7) and qd (m, N, 7)."""
        tau, qd = super().torques(B, C)
        return tau + self.losses(qd)[0], qd

    def per_joint_batch(self, B, C=None) -> np.ndarray:
        tau, qd = self.torques(np.asarray(B, float), C)
        self.evaluations += tau.shape[0]
        return self.dt * np.abs(tau * qd).sum(axis=1)

    def _tangents(self, B):
        """The base class's tangents with the losses L(qd) and their dL/dqd dqd/dB added
        (so its gradient and torque sensitivity see them)."""
        vf, tau, dtau, dqd = super()._tangents(B)
        L, dL = self.losses(vf)
        idx = np.arange(vf.shape[1])
        dtau[:, idx, idx] += dL * dqd
        return vf, tau + L, dtau, dqd

    def describe(self) -> dict:
        return {**super().describe(), "viscous_Nms_rad": self.viscous.tolist(),
                "coulomb_Nm": self.coulomb.tolist(),
                "coulomb_velocity_rad_s": self.coulomb_velocity,
                "links_mass_kg": float(sum(self.dynamics.model.inertias[j].mass
                                           for j in range(1, self.dynamics.model.njoints)))}

