"""A serial arm's regressors in its base parameters, with the known torque beside them.

:class:`BaseRegressor` is what an identifier or an adaptive controller holds: the
base columns ``S`` of the full regressors (armlab.models.regressor), the map
``beta = K theta``, a per-parameter scale and the torque that is known and not linear
in the parameters (Baxter's S1 spring; viscous damping when the model has it and the
regressor does not). The dynamics are

    M qdd + C qd + G = Y_b(q, qd, qdd) beta = tau - known(q, qd),
    p = M qd = Phi_b(q, qd) beta,     pdot = tau - known + D_b(q, qd) beta.

Torque metric. Base parameters mix kilograms, kg m and kg m^2, so their raw
magnitudes say little about how much they matter. ``H = mean(Y_b^T Y_b) / n`` over
random states (seeded) is the metric in which ``|d beta|_H`` is the RMS change of the
joint torques that a change ``d beta`` causes; ``scale = sqrt(diag H)`` (N m per unit
of each parameter) is its diagonal part and ``L`` (upper triangular, ``L^T L = H``)
its square root. An identifier that works on ``L beta`` (or ``scale * beta``) measures
parameter changes by their effect on the torque (armlab.controllers.balsi_chain).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
import pinocchio as pin

from armlab.models.regressor import (
    DEFAULT_BASE_SAMPLES,
    ArmRegressor,
    BaseParameters,
    arm_regressor,
    base_parameters,
)

DEFAULT_SCALE_SAMPLES = 200


@dataclass
class BaseRegressor:
    """Base-parameter regressors of one arm.

    Attributes:
        full: the :class:`ArmRegressor`.
        base: the :class:`BaseParameters` (columns ``S``, map ``K``).
        known: ``known(q, qd) -> (n,)`` torque outside the parametrization (or None).
        scale: ``(p,)`` N m per unit of each base parameter.
    """

    full: ArmRegressor
    base: BaseParameters
    known: Callable | None = None
    scale: np.ndarray | None = None

    def __post_init__(self):
        self.S = self.base.columns
        self.n = self.full.n
        self.p = self.base.size
        Q, V, A = self.full.random_states(DEFAULT_SCALE_SAMPLES, seed=2)
        Y = np.vstack([self.full.torque(q, v, a)[:, self.S] for q, v, a in zip(Q, V, A)])
        self.torque_metric = Y.T @ Y / Y.shape[0]
        self.L = np.linalg.cholesky(self.torque_metric).T
        if self.scale is None:
            self.scale = np.sqrt(np.diag(self.torque_metric))
        self._zero = np.zeros(self.n)

    @property
    def names(self) -> tuple:
        return self.base.names

    def known_torque(self, q, v) -> np.ndarray:
        return self._zero.copy() if self.known is None else np.asarray(self.known(q, v), float)

    def momentum_rows(self, q, v) -> tuple[np.ndarray, np.ndarray]:
        """``(Phi_b, D_b)``."""
        Phi, D = self.full.momentum_rows(q, v)
        return Phi[:, self.S], D[:, self.S]

    def torque(self, q, v, a) -> np.ndarray:
        """``Y_b`` (without the known torque)."""
        return self.full.torque(q, v, a)[:, self.S]

    def slotine_li(self, q, v, w, a) -> np.ndarray:
        """``Y_b`` of ``M a + C(q, qd) w + G`` (without the known torque)."""
        return self.full.slotine_li(q, v, w, a)[:, self.S]

    def of_theta(self, theta) -> np.ndarray:
        """``beta = K theta``."""
        return self.base.of(theta)

    def of_model(self, model: pin.Model, extra=None) -> np.ndarray:
        """Base parameters of a Pinocchio model with the same kinematics (its inertias),
        plus ``extra`` full parameters (e.g. a payload's) if given."""
        theta = self.full.parameters_of(model)
        if extra is not None:
            theta = theta + np.asarray(extra, float)
        return self.base.of(theta)

    def inverse_dynamics(self, beta, q, v, a) -> np.ndarray:
        """``Y_b beta + known``: the torque that the model ``beta`` predicts."""
        return self.torque(q, v, a) @ np.asarray(beta, float) + self.known_torque(q, v)


def baxter_base_regressor(arm: str = "right", options=None, friction=(),
                          samples: int | None = None) -> tuple[BaseRegressor, object]:
    """``(BaseRegressor, ArmDynamics)`` of a Baxter arm; the known torque is the S1
    spring (and the URDF damping when ``options.damping`` and no viscous parameters)."""

    reg, dyn = arm_regressor(arm, options, friction)
    base = base_parameters(reg, samples or DEFAULT_BASE_SAMPLES)
    damp = dyn.damping if (dyn.options.damping and "viscous" not in reg.friction) else None

    def known(q, v):
        out = dyn.spring_term(q)
        return out if damp is None else out + damp * v

    return BaseRegressor(reg, base, known), dyn
