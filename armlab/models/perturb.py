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
    out = ArmDynamics(dyn.arm, dyn.options)
    for i in range(1, out.model.njoints):
        inertia = out.model.inertias[i]
        out.model.inertias[i] = pin.Inertia(inertia.mass * factor, inertia.lever.copy(),
                                            inertia.inertia * factor)
    out.data = out.model.createData()
    return out
