"""The arm linearized at rest at a configuration q* of its path: M(q*), the gravity and
spring stiffnesses K = dG/dq (true, with a payload, and the URDF model's parts the
designs scale), and G(q*) itself; what :mod:`armlab.controllers.predictor_analysis`
builds its one-period loop map from.

M, K_links, K_spring come from :class:`~armlab.models.dynamics.ArmDynamics` (the
URDF model); with a payload, the true M and K from a Drake plant carrying it
(:func:`payload_plant_for`). K is a Hessian of the potential, taken by central
differences of G and symmetrized.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Linearization:
    """The arm at rest at q: true M and K (payload included), and the URDF model's
    M_nom, K_links, K_spring (what the models scale)."""

    q: np.ndarray
    M: np.ndarray
    K: np.ndarray
    M_nom: np.ndarray
    K_links: np.ndarray
    K_spring: np.ndarray
    G: np.ndarray | None = None        # true G(q) (links + spring + payload)
    G_links: np.ndarray | None = None  # the URDF links' share
    G_spring: np.ndarray | None = None


def _jacobian(f, q, h: float = 1e-6) -> np.ndarray:
    n = q.size
    J = np.empty((n, n))
    for j in range(n):
        dq = np.zeros(n)
        dq[j] = h
        J[:, j] = (f(q + dq) - f(q - dq)) / (2 * h)
    return 0.5 * (J + J.T)  # a Hessian of the potential: symmetric up to round-off


def linearize(dyn, q, payload_kg: float = 0.0, payload_plant=None) -> Linearization:
    """:class:`Linearization` at q; with a payload, the true M and K come from a Drake
    plant carrying it (``payload_plant``, or one built here)."""
    q = np.asarray(q, float)
    K_links = _jacobian(dyn.gravity_links, q)
    K_spring = _jacobian(dyn.spring_term, q)
    M_nom = dyn.mass_matrix(q)
    M, K = M_nom, K_links + K_spring
    G_links, G_spring = dyn.gravity_links(q), dyn.spring_term(q)
    G = G_links + G_spring
    if payload_kg > 0:
        plant = payload_plant or payload_plant_for(dyn, payload_kg)
        ctx = plant.CreateDefaultContext()

        def g(qq):
            plant.SetPositions(ctx, qq)
            return -plant.CalcGravityGeneralizedForces(ctx)

        plant.SetPositions(ctx, q)
        M = plant.CalcMassMatrix(ctx)
        K = _jacobian(g, q) + K_spring
        G = g(q) + G_spring
    return Linearization(q, M, K, M_nom, K_links, K_spring, G, G_links, G_spring)


def payload_plant_for(dyn, payload_kg: float):
    """A finalized Drake plant of the arm with the payload sphere (no spring)."""
    from pydrake.multibody.plant import MultibodyPlant

    from armlab.models.arm import load_arm
    from armlab.models.payload import Payload, add_payload_body
    from armlab.models.plant import add_arm

    chain = load_arm(dyn.arm, dyn.options)
    plant = MultibodyPlant(0.0)
    inst = add_arm(plant, dyn.arm, dyn.options, chain=chain)
    add_payload_body(plant, chain.end_effectors[0], Payload(float(payload_kg)), inst)
    plant.Finalize()
    return plant


def gravity_growth_rates(lin: Linearization) -> np.ndarray:
    """sqrt of the positive eigenvalues of M^-1 (-dG/dq), 1/s: how fast the bare arm
    falls away from q* (its open-loop unstable poles), largest last."""
    L = np.linalg.cholesky(lin.M)
    Li = np.linalg.inv(L)
    lam = np.linalg.eigvalsh(Li @ (-lin.K) @ Li.T)
    return np.sqrt(np.sort(lam[lam > 0]))


def effective_damping(lin: Linearization, rate: float) -> np.ndarray:
    """The local damping the diagrams use at this configuration (rate / (M^-1)_ii)."""
    return float(rate) / np.diag(np.linalg.inv(lin.M_nom))
