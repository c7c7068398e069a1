"""The two-link arm of the seed's Chapter 4: plant builder, lumped parameters, closed form.

The model source is ``urdf/two_link.urdf`` (the physical parameters stated in Sec. 4.3),
loaded through the package map (``package://armlab_models/urdf/two_link.urdf``). The
lumped parameters of (4.42)-(4.44) are *read from the plant* (:func:`lumped_parameters`)
and never typed into code. The closed-form terms below are (4.42)-(4.44) written as
functions of the lumped parameters: they are the structure the certainty-equivalence
controller and the identifiers need (``M(q, theta_hat)``), and the tests check them
against Drake, Pinocchio and the Euler-Lagrange oracle.

Conventions (those of (4.44) as printed): joint axes along +y of a base whose z axis is
up, so link heights are ``-l sin(q1)``. ``G`` is the generalised gravity force of
``M(q) qdd + C(q, qd) qd + G(q) = tau``. G vanishes at q1 = +-pi/2, q2 in {0, pi};
``UPRIGHT = (-pi/2, 0)`` is the fully extended, unstable equilibrium (maximum
potential energy), ``(pi/2, 0)`` the hanging, stable one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant

from armlab.errors import ArmlabInputError

MODELS_DIR = Path(__file__).resolve().parent
PACKAGE_XML = MODELS_DIR / "package.xml"
TWO_LINK_URDF = MODELS_DIR / "urdf" / "two_link.urdf"
TWO_LINK_URL = "package://armlab_models/urdf/two_link.urdf"
JOINTS = ("joint1", "joint2")
LINKS = ("link1", "link2")
DEFAULT_GRAVITY = 9.81

#: The fully extended, unstable equilibrium under the sign convention of (4.44).
UPRIGHT = (-0.5 * math.pi, 0.0)


def add_two_link(plant: MultibodyPlant, gravity: float = DEFAULT_GRAVITY):
    """Add the two-link arm to an unfinalized plant, base welded to the world."""
    if not isinstance(gravity, (int, float)) or not math.isfinite(gravity) or gravity < 0:
        raise ArmlabInputError(f"gravity must be a finite number >= 0 m/s^2, got {gravity!r}")
    parser = Parser(plant)
    parser.package_map().AddPackageXml(str(PACKAGE_XML))
    (instance,) = parser.AddModels(url=TWO_LINK_URL)
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("base", instance))
    plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, -float(gravity)])
    return instance


def make_two_link_plant(time_step: float = 0.0, gravity: float = DEFAULT_GRAVITY):
    """A finalized MultibodyPlant of the two-link arm (2 DOF, 2 actuators)."""
    if not isinstance(time_step, (int, float)) or not math.isfinite(time_step) or time_step < 0:
        raise ArmlabInputError(f"time_step must be a finite number >= 0 s, got {time_step!r}")
    plant = MultibodyPlant(time_step)
    add_two_link(plant, gravity)
    plant.Finalize()
    return plant


@dataclass(frozen=True)
class TwoLinkLumped:
    """Lumped parameters of (4.42)-(4.44).

    ``a1 = I1 + m1 lc1^2 + Ie + me lce^2 + me l1^2``, ``a2 = Ie + me lce^2``,
    ``a3 = me l1 lce cos(delta_e)``, ``a4 = me l1 lce sin(delta_e)`` (kg m^2) and the
    gravity coefficients ``b1 = (m1 lc1 + me l1) g``, ``b2 = me lce g`` (N m) of (4.44).
    """

    a1: float
    a2: float
    a3: float
    a4: float
    b1: float
    b2: float

    @property
    def theta(self) -> np.ndarray:
        """The inertial parameters ``[a1, a2, a3, a4]``: the unknowns of armlab's BaLSI."""
        return np.array([self.a1, self.a2, self.a3, self.a4])

    @property
    def gravity(self) -> np.ndarray:
        """``[b1, b2]``: the gravity coefficients, known to the controller."""
        return np.array([self.b1, self.b2])

    @property
    def seed_theta(self) -> np.ndarray:
        """The seed's parameter vector (4.50): ``[a1, a2, a3^2 - a4^2, a3 a4]``."""
        return np.array([self.a1, self.a2, self.a3**2 - self.a4**2, self.a3 * self.a4])


def lumped_parameters(plant: MultibodyPlant) -> TwoLinkLumped:
    """Lumped parameters read from a two-link plant's bodies (the URDF's inertials).

    ``a4`` comes from the end link's centre of mass off its axis (``delta_e``); (4.44)
    has no term for it, so a gravity model is only given for ``delta_e = 0``.
    """
    ctx = plant.CreateDefaultContext()
    bodies = [plant.GetBodyByName(n) for n in LINKS]
    m1, me = (b.default_mass() for b in bodies)
    com1, come = (np.asarray(b.default_com()) for b in bodies)
    # rotational inertia about each joint axis (+y through the body origin)
    i1o, ieo = (b.default_rotational_inertia().CopyToFullMatrix3()[1, 1] for b in bodies)
    j2 = plant.GetJointByName(JOINTS[1])
    l1_vec = j2.frame_on_parent().CalcPoseInBodyFrame(ctx).translation()
    if abs(l1_vec[1]) > 1e-12 or abs(l1_vec[2]) > 1e-12 or abs(com1[2]) > 1e-12 \
            or abs(come[2]) > 1e-12:
        raise ArmlabInputError(
            "two-link model: (4.44) needs both centres of mass and the elbow on the link "
            f"x axes (delta_e = 0), got com1 {com1.tolist()}, com2 {come.tolist()}, "
            f"elbow {l1_vec.tolist()}")
    l1 = float(l1_vec[0])
    g = float(-plant.gravity_field().gravity_vector()[2])
    return TwoLinkLumped(
        a1=float(i1o + ieo + me * l1**2),
        a2=float(ieo),
        a3=float(me * l1 * come[0]),
        a4=float(me * l1 * come[2]),
        b1=float((m1 * com1[0] + me * l1) * g),
        b2=float(me * come[0] * g),
    )


# --- closed form (4.42)-(4.44) as functions of the lumped parameters -------------------
# Plain float arithmetic: these run inside the controllers at every integrator stage,
# where NumPy's per-call overhead on 2x2 arrays would dominate.


def mass_matrix(q2: float, theta) -> tuple[float, float, float]:
    """(4.42): ``(M11, M12, M22)`` of ``M(q, theta)``, ``theta = [a1, a2, a3, a4]``."""
    a1, a2, a3, a4 = theta
    a5 = a3 * math.cos(q2) + a4 * math.sin(q2)
    return a1 + 2.0 * a5, a2 + a5, a2


def coriolis_ch(q2: float, theta) -> float:
    """``C_h(q) = a3 sin(q2) - a4 cos(q2)`` of (4.43)."""
    return theta[2] * math.sin(q2) - theta[3] * math.cos(q2)


def coriolis_matrix(q2: float, v1: float, v2: float, theta) -> np.ndarray:
    """(4.43): the Christoffel Coriolis matrix ``C(q, qd)``."""
    ch = coriolis_ch(q2, theta)
    return np.array([[-v2 * ch, -(v1 + v2) * ch], [v1 * ch, 0.0]])


def gravity_vector(q1: float, q2: float, b) -> tuple[float, float]:
    """(4.44): ``G(q)`` with ``b = [b1, b2] = [(m1 lc1 + me l1) g, me lce g]``."""
    c12 = math.cos(q1 + q2)
    return -b[0] * math.cos(q1) - b[1] * c12, -b[1] * c12


def mass_matrix_array(q, theta) -> np.ndarray:
    m11, m12, m22 = mass_matrix(q[1], theta)
    return np.array([[m11, m12], [m12, m22]])


def forward_dynamics(q, v, tau, theta, b) -> np.ndarray:
    """``qdd = M^-1 (tau - C qd - G)`` from the closed form (tests, post-processing)."""
    M = mass_matrix_array(q, theta)
    C = coriolis_matrix(q[1], v[0], v[1], theta)
    G = np.array(gravity_vector(q[0], q[1], b))
    return np.linalg.solve(M, np.asarray(tau, float) - C @ np.asarray(v, float) - G)
