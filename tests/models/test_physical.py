"""The physically consistent projection of a base-parameter estimate."""

import numpy as np
import pinocchio as pin
import pytest

from armlab.models.base_regressor import baxter_base_regressor
from armlab.models.kernels.arm_model import KernelModel
from armlab.models.perturb import scale_link_masses, with_base_parameters
from armlab.models.physical import is_consistent, physical_parameters, pseudo_inertia


@pytest.fixture(scope="module")
def arm():
    return baxter_base_regressor("right")


@pytest.mark.parametrize("mass, com, diag, ok", [
    (2.0, (0.1, 0.2, 0.3), (0.1, 0.2, 0.3), True),
    (1.0, (0.0, 0.0, 0.0), (0.1, 0.1, 0.1), True),
    (1.0, (0.0, 0.0, 0.0), (0.1, 0.1, 0.3), False),   # violates the triangle inequality
])
def test_pseudo_inertia_is_psd_iff_the_body_can_exist(mass, com, diag, ok):
    pi = pin.Inertia(mass, np.array(com), np.diag(diag)).toDynamicParameters()
    lam = np.linalg.eigvalsh(pseudo_inertia(pi))
    assert (lam.min() >= -1e-12) == ok
    # J = int [x; 1][x; 1]^T dm: its corner is the mass, its last column m c
    np.testing.assert_allclose(pseudo_inertia(pi)[:3, 3], mass * np.array(com), rtol=1e-12)


def test_a_consistent_estimate_is_kept(arm):
    model, dyn = arm
    theta = model.full.parameters_of(scale_link_masses(dyn, 1.2).model)
    beta = model.of_theta(theta)
    out = physical_parameters(model, beta, model.full.parameters_of(dyn.model))
    d = model.of_theta(out) - beta
    assert np.sqrt(d @ model.torque_metric @ d) < 1e-3  # N m rms over the joint box
    assert is_consistent(out, 7)


def test_an_inconsistent_estimate_becomes_an_arm_the_kernels_can_step(arm):
    """An estimate with an indefinite M (a wrist inertia made negative) comes back as
    consistent links whose M is positive definite everywhere."""
    model, dyn = arm
    theta = model.full.parameters_of(dyn.model)
    bad = theta.copy()
    bad[60 + 9] -= 0.05       # W2 link's I_zz about its frame: far below zero
    beta = model.of_theta(bad)
    assert not is_consistent(bad, 7)
    d = with_base_parameters(dyn, model, beta)
    out = model.full.parameters_of(d.model)
    assert is_consistent(out, 7, margin=0.0)
    rng = np.random.default_rng(0)
    k = KernelModel(d)
    for _ in range(20):
        q = rng.uniform(dyn.lower, dyn.upper)
        assert np.linalg.eigvalsh(d.mass_matrix(q)).min() > 0
        assert np.all(np.isfinite(k.accel(q, rng.normal(0, 1, 7), rng.normal(0, 5, 7))))
