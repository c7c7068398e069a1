"""What the robot is, beyond the seed's model (2.5): its switches and its joint-space model.

:class:`PlantConfig` holds the realistic plant's switches (shared with the
robust design's :mod:`armlab.models.plant_effects`): the URDF's joint damping, viscous
+ smooth Coulomb friction on every joint, torque saturation at the effort limits, a
payload at the gripper, and noise on the measured joint velocities. Every controller
and the energy model of the optimizers are ignorant of all of them.

:class:`PlantModel` is that plant in joint space, read from the same URDF through
Pinocchio (:class:`armlab.models.dynamics.ArmDynamics`), the payload's 10 inertial
parameters added to the gripper link's (:func:`armlab.models.payload.payload_parameters`,
exact for a rigid payload): the constants the compiled executed motion
(:mod:`armlab.controllers.tracking_kernels`) steps and the friction-aware energy
model (:mod:`armlab.optimization.plant_energy`, the oracle) evaluates. The Drake
diagram of the same plant (:mod:`armlab.diagrams.executed_motion_drake`) builds it
from the MultibodyPlant instead; the tests hold the two to each other.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from armlab.errors import ArmlabInputError
from armlab.validation import nonnegative_float
from armlab.models.dynamics import ArmDynamics
from armlab.models.kernels.chain import ChainConstants
from armlab.models.kernels.friction_plant import plant_extra
from armlab.models.kernels.spring import spring_site
from armlab.models.options import ModelOptions
from armlab.models.payload import Payload, payload_parameters
from armlab.models.plant_effects import DEFAULT_COULOMB_VELOCITY


@dataclass(frozen=True)
class PlantConfig:
    """The realistic plant's switches (all off but damping and saturation by default).

    Attributes:
        viscous: b, N m s/rad, on every joint (on top of the URDF damping).
        coulomb: c, N m, on every joint, as c tanh(qd / coulomb_velocity).
        coulomb_velocity: v_eps of the smooth Coulomb term, rad/s (> 0).
        damping: the URDF's joint damping (Baxter: 0.7 N m s/rad on every joint).
        saturate: clamp the actuator torques at the URDF's effort limits.
        payload_kg: a solid 3 cm sphere at the gripper (0: none).
        noise: standard deviation of the measured joint velocities' noise, rad/s
            (white, one draw per joint per servo period; the angles are read exactly:
            encoders resolve ~1e-4 rad, the velocity estimate is the noisy signal).
        seed: the noise's seed.
        time_step: the step of a discrete MultibodyPlant where a diagram builds one
            (0: continuous, error-controlled integration); the compiled kernels step
            their own way.
        rotor_inertia: the actuators' reflected rotor inertia rho^2 J_m, kg m^2: 0 (the
            URDF-only plant), one value for every joint, a tuple per joint, or
            ``"auto"`` (:func:`reflected_inertia_rule`). Unknown to every model unless
            the robot side's model is given it (the delay loop's ``robot.rotor_inertia``,
            the actuators' datasheet figure its firmware knows). The
            delayed loop's MultibodyPlant carries it (JointActuator rotor inertia, gear
            ratio 1: the same reflected inertia); the executed-motion kernels do not
            yet, and refuse it.
    """

    viscous: float = 0.0
    coulomb: float = 0.0
    coulomb_velocity: float = DEFAULT_COULOMB_VELOCITY
    damping: bool = True
    saturate: bool = True
    payload_kg: float = 0.0
    noise: float = 0.0
    seed: int = 0
    time_step: float = 0.0
    rotor_inertia: float | tuple | str = 0.0

    def __post_init__(self):
        nonnegative_float("viscous friction", self.viscous, "N m s/rad")
        nonnegative_float("Coulomb friction", self.coulomb, "N m")
        if nonnegative_float("Coulomb velocity scale", self.coulomb_velocity, "rad/s") == 0:
            raise ArmlabInputError("Coulomb velocity scale must be > 0 rad/s (smooth model)")
        nonnegative_float("payload", self.payload_kg, "kg")
        Payload(float(self.payload_kg))  # the physical range check
        nonnegative_float("velocity noise", self.noise, "rad/s")
        nonnegative_float("plant time step", self.time_step, "s")
        check_rotor_inertia(self.rotor_inertia, "--rotor-inertia")
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) \
                or self.seed < 0:
            raise ArmlabInputError(f"seed must be an integer >= 0, got {self.seed!r}")

    @property
    def payload(self) -> Payload:
        return Payload(float(self.payload_kg))

    @property
    def has_friction(self) -> bool:
        return self.viscous > 0 or self.coulomb > 0

    def describe(self) -> dict:
        return {"viscous_Nms_rad": float(self.viscous), "coulomb_Nm": float(self.coulomb),
                "coulomb_velocity_rad_s": float(self.coulomb_velocity),
                "urdf_damping": bool(self.damping), "saturate": bool(self.saturate),
                "payload_kg": float(self.payload_kg), "velocity_noise_rad_s": float(self.noise),
                "seed": int(self.seed)}


#: The peak acceleration a geared joint actuator gives its own rotor (reflected), rad/s^2:
#: the ``"auto"`` rule's constant (:func:`reflected_inertia_rule`).
ROTOR_PEAK_ACCELERATION = 500.0


def reflected_inertia_rule(effort_limits) -> "np.ndarray":
    """Reflected rotor inertia per joint when the URDF gives none: J_r = tau_max / a_r.

    A geared servo is sized for its peak torque tau_max; its motor's rotor, seen
    through the gear (rho^2 J_m), is what that torque accelerates at the actuator's
    free peak acceleration a_r. Harmonic-drive arm joints sit near a_r ~ 200-1000
    rad/s^2 (e.g. a 100:1 drive on a 1e-5 kg m^2 rotor with 0.5 N m: 0.1 kg m^2,
    50 N m, 500 rad/s^2); :data:`ROTOR_PEAK_ACCELERATION` = 500 rad/s^2 is the middle.
    Baxter (effort 50 N m shoulders and elbow, 15 N m wrist): 0.1 and 0.03 kg m^2,
    against link inertias about the wrist's own axis of 3e-4 kg m^2: a real joint is
    its actuator's inertia first. A documented assumption, not a measured value: pass
    the arm's figures when they are known.
    """
    return np.asarray(effort_limits, dtype=float) / ROTOR_PEAK_ACCELERATION


def check_rotor_inertia(value, name: str) -> None:
    """A rotor inertia setting: ``"auto"``, one number >= 0 or one per joint (kg m^2),
    or a one-line error naming ``name`` (the flag) and the value."""
    if isinstance(value, str):
        if value != "auto":
            raise ArmlabInputError(f"{name} must be a number, one per joint or 'auto', got "
                                   f"{value!r}")
        return
    for x in (value if isinstance(value, (tuple, list)) else (value,)):
        nonnegative_float(name, x, "kg m^2")


def rotor_inertia_values(value, effort_limits, name: str = "--rotor-inertia") -> "np.ndarray":
    """The reflected rotor inertia of every joint, kg m^2, for a setting ``value``
    (:func:`check_rotor_inertia`; ``"auto"``: :func:`reflected_inertia_rule`)."""
    n = len(effort_limits)
    if isinstance(value, str):
        return reflected_inertia_rule(effort_limits)
    out = np.broadcast_to(np.asarray(value, dtype=float), (n,)) if np.ndim(value) == 0 \
        else np.asarray(value, dtype=float)
    if out.shape != (n,):
        raise ArmlabInputError(f"{name} takes one value or {n} (one per joint), got "
                               f"{out.size}")
    return out.copy()


def rotor_inertias(config: PlantConfig, effort_limits) -> "np.ndarray":
    """The reflected rotor inertia of every joint, kg m^2, for ``config``."""
    return rotor_inertia_values(config.rotor_inertia, effort_limits)


class PlantModel:
    """The plant of ``config`` in joint space (module docstring).

    Args:
        arm: ``"right"`` or ``"left"``.
        options: the model switches of the seed's model the plant starts from (links,
            hand, spring, gravity); its ``damping`` field is replaced by
            ``config.damping``.
        config: :class:`PlantConfig`.

    Attributes:
        dyn: :class:`ArmDynamics` of the plant (payload in the gripper link).
        damping, viscous, coulomb: (n,) per joint; inv_eps = 1 / v_eps.
        chain: packed constants for the kernels; extra: the kernels' non-link forces.
    """

    def __init__(self, arm: str = "right", options: ModelOptions | None = None,
                 config: PlantConfig | None = None):
        options = (options or ModelOptions()).with_(damping=bool((config or PlantConfig()).damping))
        self.config = config = config or PlantConfig()
        dyn = ArmDynamics(arm, options)
        if not dyn.native_order:
            raise ArmlabInputError("the plant's kernels need a one-arm model")
        if config.rotor_inertia != 0.0:
            # Pinocchio's armature adds rho^2 J to M's diagonal, as the MultibodyPlant's
            # JointActuator rotor inertia does (gear ratio 1 with the reflected value)
            dyn.model.armature = dyn.model.armature + rotor_inertias(config,
                                                                     dyn.effort_limits)
        if config.payload_kg > 0:
            frame = dyn.chain.end_effectors[0]
            j, pi = payload_parameters(dyn.model, frame, config.payload)
            dyn.model.inertias[j] = dyn.model.inertias[j] + pin.Inertia.FromDynamicParameters(pi)
            dyn.data = dyn.model.createData()
        self.dyn = dyn
        n = self.n = dyn.n
        self.damping = np.asarray(dyn.damping, float) if config.damping else np.zeros(n)
        self.viscous = np.full(n, float(config.viscous))
        self.coulomb = np.full(n, float(config.coulomb))
        self.inv_eps = 1.0 / float(config.coulomb_velocity)
        self.effort_limits = np.asarray(dyn.effort_limits, float)
        self.chain = ChainConstants.from_model(dyn.model, "the executed motion's plant").packed
        self.spring, self.site = spring_site(dyn)
        self.extra = plant_extra(self.spring, self.site, self.damping, self.viscous,
                                 self.coulomb, config.coulomb_velocity)

    def joint_losses(self, v) -> np.ndarray:
        """D qd + b qd + c tanh(qd / v_eps): the torque damping and friction take (any
        leading shape, joints last)."""
        v = np.asarray(v, float)
        return (self.damping + self.viscous) * v + self.coulomb * np.tanh(v * self.inv_eps)

    def joint_losses_dv(self, v) -> np.ndarray:
        """d/dqd of :meth:`joint_losses` (diagonal, same shape as v)."""
        th = np.tanh(np.asarray(v, float) * self.inv_eps)
        return self.damping + self.viscous + self.coulomb * (1.0 - th * th) * self.inv_eps

    def holding_torque(self, q0) -> np.ndarray:
        """G(q0) of the plant (links, payload, spring): what holds it at rest at q0."""
        return self.dyn.gravity(q0)

    def describe(self) -> dict:
        return {**self.config.describe(), "damping_Nms_rad": self.damping.tolist(),
                "effort_limits_Nm": self.effort_limits.tolist()}
