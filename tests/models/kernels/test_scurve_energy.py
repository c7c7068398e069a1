"""The fused energy kernel (2.13)/(2.20) against the same sum over Pinocchio's RNEA and
the NumPy spring, on Baxter and on an arm without the spring."""

from pathlib import Path

import numpy as np
import pytest

from armlab.models.dynamics import ArmDynamics
from armlab.models.kernels import reference as ref
from armlab.models.kernels.rnea import BatchedRNEA
from armlab.models.kernels.scurve_energy import scurve_energy
from armlab.models.options import ModelOptions
from armlab.models.spring import spring_gravity_term

LAB6 = Path(__file__).resolve().parents[3] / "examples" / "data" / "lab6.urdf"
N, DT = 400, 0.02


def _scurve(dyn, seed):
    """A, C, D and m rates of an S-curve family q = A tanh(B t^C) + D inside the ranges."""
    rng = np.random.default_rng(seed)
    lo, hi = dyn.sampling_bounds()
    mid, half = 0.5 * (lo + hi), 0.25 * (hi - lo)
    A = rng.uniform(-1, 1, dyn.n) * half
    return A, mid - 0.5 * A, rng.uniform(2.5, 3.5, dyn.n), rng.uniform(0.01, 0.1, (3, dyn.n))


@pytest.mark.parametrize("options", [ModelOptions(), ModelOptions(spring=None),
                                     ModelOptions(urdf=LAB6)])
def test_fused_energy_equals_the_reference_sum(options):
    dyn = ArmDynamics("right", options)
    A, D, C, B = _scurve(dyn, 0)
    t = np.arange(N) * DT
    Cc = C[:, None]
    powers = (t ** Cc, Cc * t ** (Cc - 1.0), Cc * (Cc - 1.0) * t ** (Cc - 2.0))
    site = dyn.spring_indices[0] if dyn.spring_indices else 0
    fused = scurve_energy(BatchedRNEA(dyn.model).chain, A, D, B, powers, dyn.spring, site, DT)
    for r in range(B.shape[0]):
        u = B[r][:, None] * powers[0]
        T = np.tanh(u)
        s = 1.0 - T * T
        ud, udd = B[r][:, None] * powers[1], B[r][:, None] * powers[2]
        q, v = (A[:, None] * T + D[:, None]).T, (A[:, None] * s * ud).T
        a = (A[:, None] * s * (udd - 2.0 * T * ud * ud)).T
        tau = ref.rnea(dyn.model, dyn.data, q, v, a)
        if dyn.spring is not None:
            tau[:, site] += spring_gravity_term(q[:, site], dyn.spring)
        expect = DT * np.abs(tau * v).sum(axis=0)
        np.testing.assert_allclose(fused[r], expect, rtol=1e-12, atol=1e-12 * expect.max())
    # one trajectory alone gives its batch row bit for bit
    assert np.array_equal(scurve_energy(BatchedRNEA(dyn.model).chain, A, D, B[1:2], powers,
                                        dyn.spring, site, DT)[0], fused[1])
