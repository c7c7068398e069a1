"""The compiled S1 spring against its NumPy reference (armlab.models.spring)."""

from pathlib import Path

import numpy as np
import pytest
from numba import njit

from armlab.models.dynamics import ArmDynamics
from armlab.models.kernels.spring import (
    add_spring,
    spring_site,
    spring_torque,
    spring_vector,
)
from armlab.models.options import ModelOptions
from armlab.models.spring import DEFAULT_S1_SPRING, S1SpringParams, spring_gravity_term

LAB6 = Path(__file__).resolve().parents[3] / "examples" / "data" / "lab6.urdf"
SPRINGS = [DEFAULT_S1_SPRING, S1SpringParams(4000.0, 0.25, 0.06, 0.13, 1),
           S1SpringParams(120.0, 0.0, 0.2, 0.05, -1)]
#: same operations in the same order: only the libraries' cos/sin/sqrt may differ
REL = 1e-15


@njit
def _values(spring, q, out):
    for k in range(q.size):
        out[k] = spring_torque(spring, q[k])


@pytest.mark.parametrize("p", SPRINGS)
def test_value_equals_the_reference(p):
    q = np.random.default_rng(0).uniform(-3.0, 3.0, 5000)
    out = np.empty_like(q)
    _values(spring_vector(p), q, out)
    ref = spring_gravity_term(q, p)
    np.testing.assert_allclose(out, ref, rtol=REL, atol=REL * np.abs(ref).max())


def test_add_spring_adds_at_its_joint_only():
    p = DEFAULT_S1_SPRING
    rng = np.random.default_rng(1)
    q = rng.uniform(-2, 1, (30, 7))
    tau = rng.normal(size=(30, 7))
    tau0 = tau.copy()
    add_spring(spring_vector(p), 1, q, tau)
    np.testing.assert_allclose(tau[:, 1] - tau0[:, 1], spring_gravity_term(q[:, 1], p),
                               rtol=1e-12, atol=1e-12)
    assert np.array_equal(np.delete(tau, 1, axis=1), np.delete(tau0, 1, axis=1))


@pytest.mark.parametrize("options", [ModelOptions(spring=None),
                                     ModelOptions(urdf=LAB6)])
def test_no_spring_adds_nothing(options):
    dyn = ArmDynamics("right", options)
    vec, site = spring_site(dyn)
    assert dyn.spring is None and vec[5] == 0.0 and site == 0
    tau = np.zeros((3, dyn.n))
    add_spring(vec, site, np.ones((3, dyn.n)), tau)
    assert not tau.any()


def test_baxter_spring_site_is_s1():
    dyn = ArmDynamics("left")
    vec, site = spring_site(dyn)
    assert dyn.joint_names[site] == "left_s1" and np.array_equal(
        vec, spring_vector(DEFAULT_S1_SPRING))
