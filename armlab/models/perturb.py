"""Deliberately wrong models, for robustness studies (a controller's or predictor's
model, never the plant's, which always comes from the URDF through MultibodyPlant)."""

from __future__ import annotations

import math

import pinocchio as pin

from armlab.errors import ArmlabInputError
from armlab.models.dynamics import ArmDynamics


def scale_link_masses(dyn, factor: float):
    """A new ArmDynamics like ``dyn`` with every link's mass scaled by ``factor``.

    The rotational inertia about the centre of mass scales with it (the same shape,
    denser or lighter material) and the centres of mass stay put, so M, C and the
    links' G all scale by ``factor`` while the S1 spring term does not.

    Args:
        dyn: an :class:`armlab.models.dynamics.ArmDynamics`.
        factor: > 0, e.g. 1.1 for +10 %.
    """

    if not isinstance(factor, (int, float)) or not math.isfinite(factor) or factor <= 0:
        raise ArmlabInputError(f"link mass factor must be a finite number > 0, got {factor!r}")
    out = dyn.copy()  # the same arm, not parsed again
    for i in range(1, out.model.njoints):
        inertia = out.model.inertias[i]
        out.model.inertias[i] = pin.Inertia(inertia.mass * factor, inertia.lever.copy(),
                                            inertia.inertia * factor)
    out.model.armature = dyn.model.armature.copy()  # the actuators are not the links
    out.data = out.model.createData()
    return out


def with_rotor_inertia(dyn, inertia):
    """A new ArmDynamics like ``dyn`` whose joint-space inertia carries each actuator's
    reflected rotor inertia on its diagonal (Pinocchio's armature: M(q) + diag(J), in
    crba, aba and rnea alike, and in the compiled kernels' chain constants).

    Args:
        dyn: an :class:`armlab.models.dynamics.ArmDynamics`.
        inertia: (n,) reflected rotor inertias rho^2 J_m, kg m^2, >= 0.
    """
    import numpy as np

    J = np.asarray(inertia, dtype=float)
    if J.shape != (dyn.n,) or not np.all(np.isfinite(J)) or np.any(J < 0):
        raise ArmlabInputError(f"rotor inertia must be {dyn.n} finite values >= 0 kg m^2, "
                               f"got {inertia!r}")
    out = dyn.copy()  # the same arm, not parsed again
    for i in range(1, out.model.njoints):
        out.model.inertias[i] = dyn.model.inertias[i].copy()
    out.model.armature = out._to_pin(J.copy())  # armlab's joint order to Pinocchio's
    out.data = out.model.createData()
    return out


def with_inertial_parameters(dyn, theta):
    """A new ArmDynamics like ``dyn`` with the links' 10 inertial parameters each
    (Pinocchio's order, inertia about the link frame) set to ``theta``."""
    import numpy as np

    theta = np.asarray(theta, float)
    links = dyn.model.njoints - 1
    if theta.shape != (10 * links,) or not np.all(np.isfinite(theta)):
        raise ArmlabInputError(f"inertial parameters must be {10 * links} finite numbers, "
                               f"got shape {theta.shape}")
    out = dyn.copy()  # the same arm, not parsed again
    for j in range(1, out.model.njoints):
        out.model.inertias[j] = pin.Inertia.FromDynamicParameters(theta[10 * (j - 1):10 * j])
    out.data = out.model.createData()
    return out


def with_base_parameters(dyn, model, beta):
    """The physically consistent arm nearest the base parameters ``beta`` of ``model``
    (an :class:`armlab.models.base_regressor.BaseRegressor` of ``dyn``'s arm), as an
    ArmDynamics like ``dyn``: what an identifier's estimate makes of the arm.

    Base parameters fix the dynamics, not the individual inertias, and an estimate may
    fit no real arm at all (an M(q) indefinite where the data never went);
    :func:`armlab.models.physical.physical_parameters` finds the consistent one nearest
    in the torque metric, tie-broken towards ``dyn``'s own inertias. Friction
    parameters, if the model has any, are not carried (``dyn`` has none).
    """
    import numpy as np

    from armlab.models.physical import physical_parameters

    beta = np.asarray(beta, float)
    if beta.shape != (model.p,) or not np.all(np.isfinite(beta)):
        raise ArmlabInputError(f"base parameters must be {model.p} finite numbers, got "
                               f"shape {beta.shape}")
    theta = physical_parameters(model, beta, model.full.parameters_of(dyn.model))
    return with_inertial_parameters(dyn, theta)
