"""The energy cost (2.13)/(2.20): exact against a plain Drake loop, gradient, batch."""

import numpy as np
import pytest

from armlab.errors import ArmlabInputError
from armlab.models.options import ModelOptions
from armlab.optimization.energy import EnergyCost, drake_energy
from armlab.optimization.trajectory import B_MAX, B_MIN, seed_trajectory

OPTIONS = {
    "spring": ModelOptions(),
    "no_spring": ModelOptions(spring=None),
    "hand": ModelOptions(hand=True),
}


@pytest.fixture(scope="module")
def costs():
    return {k: EnergyCost(o) for k, o in OPTIONS.items()}


@pytest.mark.parametrize("case", list(OPTIONS))
@pytest.mark.parametrize("which", ["nominal", "random"])
def test_fast_path_equals_drake_inverse_dynamics_loop(costs, case, which):
    cost = costs[case]
    B = (seed_trajectory().B if which == "nominal"
         else np.random.default_rng(7).uniform(B_MIN, B_MAX))
    E_ref, tau_ref = drake_energy(B, OPTIONS[case])
    tau, _ = cost.torques(B[None, :])
    assert np.abs(tau[0] - tau_ref).max() <= 1e-9 * np.abs(tau_ref).max()
    assert cost.energy(B) == pytest.approx(E_ref, rel=1e-9)


def test_spring_switch_lowers_s1_energy(costs):
    on = costs["spring"].report()
    off = costs["no_spring"].report()
    assert on.per_joint_J[1] < off.per_joint_J[1]
    assert np.allclose(np.delete(on.per_joint_J, 1), np.delete(off.per_joint_J, 1), rtol=1e-12)


@pytest.mark.parametrize("case", ["spring", "no_spring"])
@pytest.mark.parametrize("seed", [0, 1])
def test_gradient_is_exact(costs, case, seed):
    cost = costs[case]
    rng = np.random.default_rng(seed)
    B = rng.uniform(B_MIN * 1.1, B_MAX * 0.9)
    E, g = cost.gradient(B)
    assert E == pytest.approx(cost.energy(B), rel=1e-13)
    for j in range(7):
        h = 1e-5 * B[j]
        e = np.zeros(7)
        e[j] = h
        fd = (cost.energy(B + e) - cost.energy(B - e)) / (2 * h)
        assert g[j] == pytest.approx(fd, rel=1e-5, abs=1e-6 * np.abs(g).max())


def test_batch_entry_point_is_bitwise_the_single_evaluation(costs):
    cost = costs["spring"]
    Bs = np.random.default_rng(2).uniform(B_MIN, B_MAX, (19, 7))
    batch = cost.energy_batch(Bs)
    assert np.array_equal(batch, np.array([cost.energy(b) for b in Bs]))
    assert np.array_equal(cost.energy_batch(Bs[3:5]), batch[3:5])


def test_batch_with_C(costs):
    cost = costs["spring"]
    B = seed_trajectory().B
    C = seed_trajectory().C
    assert cost.energy_batch(B[None, :], C=C)[0] == cost.energy(B)
    other = cost.energy_batch(B[None, :], C=C + 0.2)[0]
    ref = EnergyCost(trajectory=seed_trajectory().with_C(C + 0.2)).energy(B)
    assert other == pytest.approx(ref, rel=1e-12)
    with pytest.raises(ArmlabInputError, match="C must be"):
        cost.energy_batch(B[None, :], C=np.ones(7))


def test_report_breakdown_and_limits(costs):
    r = costs["spring"].report()
    assert r.per_joint_J.sum() == pytest.approx(r.energy_J, rel=1e-14)
    assert r.tau.shape == (800, 7) and r.qd.shape == (800, 7)
    assert r.limit_violations == []
    assert r.damping_energy_J == 0.0
    assert r.energy_with_damping_J == pytest.approx(r.energy_J, rel=1e-13)
    # a cost with tighter effort limits reports violations naming joint and peak
    tight = EnergyCost()
    tight.effort_limits = tight.effort_limits * 0.01
    v = tight.report().limit_violations
    assert {x["kind"] for x in v} == {"effort"} and v[0]["peak"] > v[0]["limit"]


def test_damping_is_reported_separately(costs):
    damped = EnergyCost(ModelOptions(damping=True))
    r = damped.report()
    assert r.energy_J == pytest.approx(costs["spring"].report().energy_J, rel=1e-14)
    expected = float(0.01 * (0.7 * r.qd ** 2).sum())
    assert r.damping_energy_J == pytest.approx(expected, rel=1e-12) and expected > 0
    assert r.energy_with_damping_J > r.energy_J - 1e-9


def test_bad_inputs(costs):
    cost = costs["spring"]
    with pytest.raises(ArmlabInputError, match="outside the bounds"):
        cost.energy(B_MAX * 2)
    with pytest.raises(ArmlabInputError, match="7 entries"):
        cost.energy(np.ones(3) * 0.01)
    with pytest.raises(ArmlabInputError, match="shape"):
        cost.energy_batch(np.ones((2, 6)))
    with pytest.raises(ArmlabInputError, match="N must be"):
        EnergyCost(N=0)
    with pytest.raises(ArmlabInputError, match="dt must be"):
        EnergyCost(dt=0.0)
