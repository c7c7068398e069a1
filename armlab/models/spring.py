"""The preloaded spring at joint S1, (2.3)-(2.4), as formulas and as a Drake system.

Potential (2.3): P_s = 1/2 k_eq x^2, displacement (2.4):
x = x0 - sqrt(a^2 + b^2 - 2 a b cos(theta)), theta = pi/2 + psi, psi = -q2.

Geometry implied by (2.4): the spring joins a point at distance ``b`` from the S1
axis on the upper shoulder to a point at distance ``a`` on the lower shoulder, theta
being the angle between them at the axis and ``L`` their distance (law of cosines).
With psi = -q2 as printed, theta falls as the arm is lowered (q2 > 0 lowers it in the
URDF, whose S1 range -123...+60 degrees matches Table 2.2), so the anchor is *below*
the axis and only a compressed spring (x > 0) pushes the arm up, against gravity.

The seed publishes none of k_eq, x0, a, b, and no public source does. The defaults
below (one documented place) are a *physical* choice, not a fit to a printed result:

* a = 0.06 m: the lever sits inside the S1 housing, whose radius is that of the
  lower shoulder's collision cylinder in the manufacturer's URDF;
* b = 0.1361 m: the anchor is half way down the upper-shoulder column (centre of its
  0.2722 m collision cylinder);
* x0 = 0.2722 m: the longest spring the column can hold; x > 0 (preloaded in
  compression) over the whole S1 range;
* k_eq: the least-squares stiffness that best offsets the S1 gravity torque over
  S1's whole range, averaged over uniformly distributed E0...W2, for the 7-link arm
  at g = 9.81 (:func:`armlab.models.spring_fit.fit_s1_spring`; the test suite checks
  that the default is its output). It lowers the rms S1 holding torque from 27.7 to
  11.4 N m.

A finding, tested in ``tests/models/test_spring.py``: with psi = -q2 as printed, the
spring that would offset S1's gravity best (unconstrained least squares) has a
*negative* stiffness; a spring of this geometry balances the arm almost exactly only
with psi = +q2, as a zero-free-length tension spring. ``psi_sign`` lets users try that.

Where the spring is computed: here, the formulas (NumPy, arrays or scalars; the
reference) and :func:`spring_term_function`, their scalar form for Python hot loops
(ArmDynamics, kappa, the plant's :class:`S1Spring`, the reference predictor), the same
operations in the same order; compiled, :mod:`armlab.models.kernels.spring`.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from armlab.errors import ArmlabInputError


@dataclass(frozen=True)
class S1SpringParams:
    """Constants of (2.3)-(2.4), SI units.

    Attributes:
        k_eq: equivalent stiffness of the spring pack, N/m.
        x0: free length, m.
        a: lever from the S1 axis on the lower shoulder, m.
        b: anchor distance from the S1 axis on the upper shoulder, m.
        psi_sign: psi = psi_sign * q2; the seed prints psi = -q2.
    """

    k_eq: float
    x0: float
    a: float
    b: float
    psi_sign: int = -1

    def __post_init__(self):
        for name in ("k_eq", "x0", "a", "b"):
            value = getattr(self, name)
            if not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ArmlabInputError(f"spring {name} must be a finite number, got {value!r}")
        for name in ("a", "b"):
            if getattr(self, name) <= 0:
                raise ArmlabInputError(f"spring {name} must be > 0 m, got {getattr(self, name)!r}")
        if self.psi_sign not in (-1, 1):
            raise ArmlabInputError(f"spring psi_sign must be -1 or +1, got {self.psi_sign!r}")
        if self.k_eq < 0:
            raise ArmlabInputError(f"spring k_eq must be >= 0 N/m, got {self.k_eq!r}")

    def as_dict(self) -> dict:
        return asdict(self)


#: Default S1 spring, see the module docstring; regenerate with
#: ``python tools/fit_s1_spring.py``.
DEFAULT_S1_SPRING = S1SpringParams(
    k_eq=4.5027380404e03,
    x0=0.2722,
    a=0.06,
    b=0.1361,
)


def spring_angle(q2, p: S1SpringParams):
    """theta = pi/2 + psi with psi = psi_sign * q2 (text below (2.4): psi = -q2)."""
    return 0.5 * np.pi + p.psi_sign * np.asarray(q2, dtype=float)


def spring_length(q2, p: S1SpringParams):
    """Distance between the spring's attachment points, sqrt(a^2+b^2-2ab cos theta)."""
    theta = spring_angle(q2, p)
    return np.sqrt(p.a**2 + p.b**2 - 2.0 * p.a * p.b * np.cos(theta))


def spring_displacement(q2, p: S1SpringParams):
    """Spring compression x of (2.4); positive when shorter than its free length."""
    return p.x0 - spring_length(q2, p)


def spring_potential(q2, p: S1SpringParams):
    """Spring part of the potential (2.3), 1/2 k_eq x^2, in J."""
    return 0.5 * p.k_eq * spring_displacement(q2, p) ** 2


def spring_gravity_term(q2, p: S1SpringParams):
    """The spring's share of G_2 = dP/dq2 in (2.6), N m.

    dx/dq2 = -psi_sign a b sin(theta) / L, since dtheta/dq2 = psi_sign.
    """
    theta = spring_angle(q2, p)
    length = spring_length(q2, p)
    return -p.psi_sign * p.k_eq * (p.x0 - length) * p.a * p.b * np.sin(theta) / length


def spring_gravity_term_dq(q2, p: S1SpringParams):
    """d/dq2 of :func:`spring_gravity_term`, N m/rad (analytic): the spring's share of
    the energy gradient (:meth:`armlab.optimization.energy.EnergyCost.gradient`).

    G_s = -sigma k a b (x0 sin(theta)/L - sin(theta)), theta = pi/2 + sigma q2,
    dL/dtheta = a b sin(theta)/L, so with sigma^2 = 1:
    dG_s/dq2 = -k a b (x0 cos/L - x0 a b sin^2/L^3 - cos).

    There is deliberately no compiled copy: NumPy's vectorized L ** 3 and any compiled
    form differ in the last bit, and the time-energy NLP from the nominal start
    (``armlab energy time-energy``) ends at a visibly different point for that bit.
    """
    theta = spring_angle(q2, p)
    L = spring_length(q2, p)
    c, s = np.cos(theta), np.sin(theta)
    return -p.k_eq * p.a * p.b * (p.x0 * c / L - p.x0 * p.a * p.b * s * s / L ** 3 - c)


def spring_term_function(p: S1SpringParams | None):
    """:func:`spring_gravity_term` for one float, as a closure with ``math`` and the
    constants folded (Python hot loops: the plant's spring, kappa, the reference
    predictor; about 0.2 us a call). The same operations in the same order, so the
    same bits. None for no spring."""
    if p is None:
        return None
    c0, sign = 0.5 * math.pi, float(p.psi_sign)
    a2b2, two_ab = p.a * p.a + p.b * p.b, 2.0 * p.a * p.b
    k, x0, a, b = -p.psi_sign * p.k_eq, p.x0, p.a, p.b
    cos, sin, sqrt = math.cos, math.sin, math.sqrt

    def term(q2: float) -> float:
        theta = c0 + sign * q2
        length = sqrt(a2b2 - two_ab * cos(theta))
        return k * (x0 - length) * a * b * sin(theta) / length

    return term


class S1Spring(LeafSystem):
    """Generalized force of the S1 springs, -dP_s/dq, for a plant's state.

    Adds (2.3)-(2.4) to a MultibodyPlant through its ``applied_generalized_force``
    port (Drake has no spring force element of this geometry).

    Ports:
        state (input): the plant's state [q; v], size nq + nv.
        generalized_force (output): size nv, nonzero only at the S1 velocity indices.
    """

    def __init__(self, params: S1SpringParams, num_positions: int, num_velocities: int,
                 s1_position_indices, s1_velocity_indices):
        super().__init__()
        self._params = params
        self._term = spring_term_function(params)
        self._nv = num_velocities
        self._qi = np.asarray(s1_position_indices, dtype=int)
        self._vi = np.asarray(s1_velocity_indices, dtype=int)
        self._qi_list, self._vi_list = self._qi.tolist(), self._vi.tolist()
        self._input = self.DeclareVectorInputPort("state", num_positions + num_velocities)
        # Depends only on the state input: declaring it avoids spurious algebraic loops.
        self.DeclareVectorOutputPort(
            "generalized_force", BasicVector(num_velocities), self._calc,
            prerequisites_of_calc={self.all_input_ports_ticket()},
        )

    @property
    def params(self) -> S1SpringParams:
        return self._params

    def _calc(self, context, output):
        # Called at every derivative evaluation of a continuous plant: the scalar
        # closure costs a tenth of the vectorized form on one or two joints.
        x = self._input.Eval(context)
        tau = np.zeros(self._nv)
        for qi, vi in zip(self._qi_list, self._vi_list):
            tau[vi] = -self._term(float(x[qi]))
        output.SetFromVector(tau)
