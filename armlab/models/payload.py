"""An object held at the gripper: its physical checks, its Drake body, its parameters.

The plant carries the payload as a rigid body welded to the gripper frame; every
controller model is ignorant of it. Because the payload is rigid on the last link,
its 10 inertial parameters add to that link's (armlab.models.regressor): the true
parameter vector of a plant with a payload is still in the regressor's span.

Physical ranges, chosen on task grounds (Baxter's rated payload is 2.2 kg):

* mass in [0, :data:`MAX_MASS_KG`] kg;
* centre of mass within :data:`COM_BOX_M` of the gripper endpoint on every axis
  (a held object, not a pole);
* rotational inertia about the centre of mass symmetric positive definite with its
  principal moments satisfying the triangle inequalities (a rigid body's).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from armlab.errors import ArmlabInputError
from armlab.validation import as_vector, finite_float

MAX_MASS_KG = 10.0
COM_BOX_M = 0.3
#: Default shape: the solid 3 cm sphere of armlab.diagrams.delay.add_payload.
DEFAULT_RADIUS_M = 0.03


@dataclass(frozen=True)
class Payload:
    """A rigid payload at the gripper.

    Attributes:
        mass: kg.
        com: centre of mass in the gripper frame, m.
        inertia: 3x3 rotational inertia about the centre of mass, gripper axes, kg m^2;
            None: a solid sphere of :data:`DEFAULT_RADIUS_M`.
    """

    mass: float = 0.0
    com: tuple = (0.0, 0.0, 0.0)
    inertia: tuple | None = field(default=None)

    def __post_init__(self):
        m = finite_float("payload mass", self.mass)
        if m < 0:
            raise ArmlabInputError(f"payload mass must be >= 0 kg, got {self.mass!r}")
        if m > MAX_MASS_KG:
            raise ArmlabInputError(
                f"payload mass {self.mass!r} kg is beyond the physical range "
                f"[0, {MAX_MASS_KG:g}] kg")
        c = as_vector("payload centre of mass", self.com, 3)
        out = np.flatnonzero(np.abs(c) > COM_BOX_M)
        if out.size:
            k = int(out[0])
            raise ArmlabInputError(
                f"payload centre of mass {c.tolist()} m is outside the box |c| <= {COM_BOX_M:g} m "
                f"of the gripper (axis {'xyz'[k]})")
        object.__setattr__(self, "mass", m)
        object.__setattr__(self, "com", tuple(c.tolist()))
        if self.inertia is not None:
            I = np.asarray(as_vector("payload inertia", np.ravel(self.inertia), 9)).reshape(3, 3)
            check_rotational_inertia(I, m)
            object.__setattr__(self, "inertia", tuple(I.ravel().tolist()))

    @property
    def central_inertia(self) -> np.ndarray:
        """3x3 inertia about the centre of mass."""
        if self.inertia is None:
            return 0.4 * self.mass * DEFAULT_RADIUS_M ** 2 * np.eye(3)
        return np.array(self.inertia, float).reshape(3, 3)

    def describe(self) -> dict:
        return {"mass_kg": self.mass, "com_m": list(self.com),
                "central_inertia_kg_m2": self.central_inertia.tolist(),
                "shape": "solid sphere r = 0.03 m" if self.inertia is None else "given"}


def check_rotational_inertia(I: np.ndarray, mass: float) -> None:
    """One-line error unless ``I`` is a rigid body's inertia about its centre of mass."""
    if not np.allclose(I, I.T, rtol=0, atol=1e-12):
        raise ArmlabInputError(f"payload inertia must be symmetric, got {I.tolist()}")
    eig = np.linalg.eigvalsh(I)
    if mass == 0.0 and np.all(I == 0.0):
        return
    if eig.min() <= 0:
        raise ArmlabInputError(
            f"payload inertia must be positive definite, got eigenvalues {eig.tolist()}")
    a, b, c = eig
    if a + b < c * (1 - 1e-9):
        raise ArmlabInputError(
            f"payload inertia violates the triangle inequality of a rigid body: principal "
            f"moments {eig.tolist()}")


def payload_parameters(model: pin.Model, frame: str, payload: Payload) -> tuple[int, np.ndarray]:
    """``(joint, pi)``: the payload's 10 inertial parameters in the frame of the joint
    carrying ``frame`` (Pinocchio order), to be added to that link's."""
    kind = pin.FrameType.BODY if model.existFrame(frame, pin.FrameType.BODY) else None
    if kind is None and not model.existFrame(frame):
        raise ArmlabInputError(f"frame {frame!r} is not in the model")
    f = model.frames[model.getFrameId(frame, kind) if kind is not None else model.getFrameId(frame)]
    inertia = pin.Inertia(payload.mass, np.array(payload.com), payload.central_inertia)
    return int(f.parentJoint), f.placement.act(inertia).toDynamicParameters()


def add_payload_body(plant, frame_name: str, payload: Payload, instance, name: str = "payload"):
    """Weld the payload to ``frame_name`` of an unfinalized plant (nothing when massless)."""
    from pydrake.multibody.tree import RotationalInertia, SpatialInertia

    if payload.mass == 0.0:
        return None
    I = payload.central_inertia
    spatial = SpatialInertia.MakeFromCentralInertia(
        payload.mass, np.array(payload.com),
        RotationalInertia(I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]))
    body = plant.AddRigidBody(name, instance, spatial)
    plant.WeldFrames(plant.GetFrameByName(frame_name), body.body_frame())
    return body
