"""The compiled, batched RNEA against Pinocchio's rnea and computeRNEADerivatives."""

import numpy as np
import pinocchio as pin
import pytest

from armlab.errors import ArmlabInputError
from armlab.models.dynamics import ArmDynamics
from armlab.models.kernels.rnea import BatchedRNEA
from armlab.models.options import ModelOptions


@pytest.mark.parametrize("arm, hand", [("right", False), ("left", True)])
def test_values_and_tangents_match_pinocchio(arm, hand):
    dyn = ArmDynamics(arm, ModelOptions(hand=hand))
    rnea = BatchedRNEA(dyn.model)
    rng = np.random.default_rng(3)
    M, T = 40, 3
    q = rng.uniform(dyn.lower, dyn.upper, (M, 7))
    v, a = rng.normal(size=(M, 7)), rng.normal(size=(M, 7))
    dq, dv, da = (rng.normal(size=(M, T, 7)) for _ in range(3))
    tau = rnea(q, v, a)
    tau2, dtau = rnea.with_tangents(q, v, a, dq, dv, da)
    assert np.array_equal(tau, tau2)
    for k in range(M):
        ref = pin.rnea(dyn.model, dyn.data, q[k], v[k], a[k])
        assert np.abs(tau[k] - ref).max() <= 1e-12 * max(1.0, np.abs(ref).max())
        Jq, Jv, Ma = pin.computeRNEADerivatives(dyn.model, dyn.data, q[k], v[k], a[k])
        Ma = np.triu(Ma) + np.triu(Ma, 1).T
        for t in range(T):
            d_ref = Jq @ dq[k, t] + Jv @ dv[k, t] + Ma @ da[k, t]
            assert np.abs(dtau[k, t] - d_ref).max() <= 1e-12 * max(1.0, np.abs(d_ref).max())


def test_sparse_tangents_equal_dense_ones():
    """Tangents that start at a later joint are skipped until then: same numbers."""
    dyn = ArmDynamics("right")
    rnea = BatchedRNEA(dyn.model)
    rng = np.random.default_rng(0)
    q, v, a = (rng.normal(size=(5, 7)) for _ in range(3))
    dq = np.zeros((5, 7, 7))
    for j in range(7):
        dq[:, j, j] = rng.normal(size=5)
    _, d_sparse = rnea.with_tangents(q, v, a, dq, dq * 0.5, dq * 2.0)
    for j in range(7):
        one = dq[:, j:j + 1, :]
        dense = one + 1e-300  # every joint seeded (tiny), so nothing is skipped
        _, d = rnea.with_tangents(q, v, a, dense, 0.5 * dense, 2.0 * dense)
        assert np.allclose(d[:, 0], d_sparse[:, j], rtol=1e-13, atol=1e-13)


def test_batch_composition_does_not_change_any_bit():
    dyn = ArmDynamics("right")
    rnea = BatchedRNEA(dyn.model)
    rng = np.random.default_rng(1)
    q, v, a = (rng.normal(size=(30, 7)) for _ in range(3))
    full = rnea(q, v, a)
    assert np.array_equal(full[7:11], rnea(q[7:11], v[7:11], a[7:11]))


def test_rejects_a_tree():
    dyn = ArmDynamics("both")
    with pytest.raises(ArmlabInputError, match="serial chain"):
        BatchedRNEA(dyn.model)
