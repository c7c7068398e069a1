"""The prior BaLSI's first estimates start from: what Theta says about the unknowns,
as a covariance of the base parameters, and the identifier's coordinates it gives.

Why. An update resolves only the eigen-directions of ``G`` the batch excites
(armlab.controllers.balsi_ldp) and keeps "the previous estimate" along the rest; but
which complement is kept depends on the metric of the least increment
``|th - th_i|``. In the joint metric (armlab.models.physical.joint_metric) the kept
complement is orthogonal in torque terms, and nothing in it knows that the errors of
the initial model are correlated: a wrong link mass moves that link's mass, first
moments and inertias together, a payload moves the last link's ten parameters
together. Setting the resolved directions to the data and keeping the orthogonal
rest breaks those correlations: on pick-and-place with -22 % links and 1.3 kg, the
first estimate (one hold interval at rest, 9 of 43 directions resolved, each right
to 1e-5) predicted the path's torque worse than the errors it had resolved implied
(10 % of the identified torque; the truth with only the unresolved part kept at the
prior: 22 %).

The rule. The least increment in the metric of the prior covariance ``P0`` of the
base parameters (``th = C^-1 beta`` with ``P0 = C C^T``): (4.20) then returns the
minimum-variance estimate given the resolved directions, i.e. it moves every
direction by what the data imply through the prior correlation, and keeps the
prior where the data say nothing (the estimate of a Gaussian prior conditioned on
exact linear data). ``P0`` is built from the generators of Theta
(armlab.diagrams.balsi_arm_cases.parameter_box), each an independent uniform
variable on its interval (variance = half-width^2 / 3):

* each link's mass factor in ``LINK_FACTOR_RANGE`` (moves ``K theta_i``, the link's
  whole contribution);
* each of the payload's ten parameters within its box bound (:func:`payload_map`);
* each link's own spread beyond its factor (:func:`link_spread`: centre of mass
  within 1 cm, inertia entries within 5 %), so that no combination the URDF's
  shapes do not contain is excluded;
* a floor, each base parameter independently within :data:`FLOOR_FRACTION` of its
  half-width in Theta, so that ``P0`` is positive definite even along directions
  only massless links reach.

These are the box's own statements (no constant is new but the floor, which only
matters where the others vanish). With it (and the numerical rank of G,
armlab.diagrams.balsi_arm_cases.DEFAULT_RANK_RTOL) the first estimate at that point is
2.2e-4 of the identified torque (0.02 s; the first hold interval gives none: its 14
equations fix 14 directions and leave no residual to judge them by); over the region
of ``armlab balsi region`` see docs/balsi.md.
"""

from __future__ import annotations

import numpy as np

from armlab.diagrams.balsi_arm_cases import LINK_FACTOR_RANGE, link_spread, payload_map
from armlab.diagrams.balsi_scale import ArmScale

#: Each base parameter's independent part of the prior, as a fraction of its
#: half-width in Theta: far below every physical generator, it only makes P0
#: positive definite.
FLOOR_FRACTION = 1e-3


def prior_covariance(model, lower, upper, frame: str = "right_gripper",
                     scale: ArmScale | None = None) -> np.ndarray:
    """``P0`` (p x p) of the base parameters of ``model`` (module docstring); ``lower``,
    ``upper``: the box Theta of the same model, frame and arm ``scale``
    (armlab.diagrams.balsi_scale)."""
    pmodel = model.full.model
    K = model.base.K
    half = 0.5 * (LINK_FACTOR_RANGE[1] - LINK_FACTOR_RANGE[0])
    cols = []
    for j in range(1, pmodel.njoints):
        pi = pmodel.inertias[j].toDynamicParameters()
        Kl = K[:, 10 * (j - 1):10 * j]
        cols.append((half * (Kl @ pi))[:, None])
        cols.append(Kl * link_spread(pi, scale)[None, :])
    Kj, bound = payload_map(model, frame, scale)
    cols.append(Kj * bound[None, :])
    cols.append(np.diag(FLOOR_FRACTION * 0.5 * (np.asarray(upper) - np.asarray(lower))))
    Gm = np.hstack(cols)
    return Gm @ Gm.T / 3.0


__all__ = ["FLOOR_FRACTION", "prior_covariance"]
