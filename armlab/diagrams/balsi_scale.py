"""How big an arm is next to Baxter's right arm, the arm the 7-DOF BaLSI's defaults
are stated for, so that those defaults follow the arm.

What is Baxter-sized in the BaLSI case (armlab.diagrams.balsi_arm_cases): the default
payload (1 kg, a solid 3 cm sphere), the box Theta's payload (at most 2.5 kg, centre
of mass within 0.15 m, radius of gyration at most 0.1 m) and the spread given to an
idealized URDF's links (centre of mass within 1 cm). A 1 kg payload is 5 % of
Baxter's arm and 40-50 % of its rated 2.2 kg, but twice the whole SO-101 arm (0.49
kg of links): the default made BaLSI's plant a different experiment on a small arm,
and on the SO-100/101, iCub and Romeo arms it diverged.

The rule: masses scale with the arm's moving mass (the sum of its link masses),
lengths with its size, the radius of gyration of its links about its first joint
(at the zero configuration: where the arm's mass is, which a payload's lever arm
is compared with), each relative to Baxter's right arm, loaded from its URDF like any other arm. So every arm carries
the same payload relative to its own mass, and Theta admits the same payloads
relative to the arm, as Baxter's case; the task is the same relative identification
problem on every arm. On Baxter both ratios are exactly 1 and nothing changes.
Effort limits were not used: several URDFs state the same limit on every joint
(SO-100: 35 N m each), which says nothing about the arm.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ArmScale:
    """An arm's moving mass and length relative to Baxter's right arm (module
    docstring); the default is Baxter's."""

    mass: float = 1.0
    length: float = 1.0

    def describe(self) -> dict:
        return {"mass_ratio": self.mass, "length_ratio": self.length}


def arm_size(model) -> tuple[float, float]:
    """``(moving mass kg, length m)`` of the chain of the BaseRegressor ``model``: the sum
    of its link masses and their radius of gyration about the first joint at the zero
    configuration (module docstring)."""
    import pinocchio as pin

    pm = model.full.model
    data = pm.createData()
    pin.forwardKinematics(pm, data, pin.neutral(pm))
    origin = data.oMi[1].translation
    masses = np.array([pm.inertias[j].mass for j in range(1, pm.njoints)])
    d2 = np.array([np.sum((data.oMi[j].act(pm.inertias[j].lever) - origin) ** 2)
                   for j in range(1, pm.njoints)])
    mass = float(masses.sum())
    return mass, float(np.sqrt(masses @ d2 / mass))


def arm_scale(model) -> ArmScale:
    """The :class:`ArmScale` of ``model`` against Baxter's right arm from armlab's
    URDF."""
    from armlab.diagrams.balsi_arm import arm_model

    m0, l0 = arm_size(arm_model()[0])
    m, length = arm_size(model)
    return ArmScale(m / m0, length / l0)


__all__ = ["ArmScale", "arm_scale", "arm_size"]
