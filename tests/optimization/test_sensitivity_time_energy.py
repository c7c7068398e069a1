"""Sobol/Morris sensitivity (Sec. 2.4.2) and time-energy (2.63)-(2.64)."""

import math

import numpy as np
import pytest

from armlab.errors import ArmlabInputError
from armlab.optimization.energy import EnergyCost
from armlab.optimization.sensitivity import problem, run_sensitivity
from armlab.optimization.time_energy import TimeEnergy, tf_fit, tf_settle
from armlab.optimization.trajectory import seed_trajectory

#: Table 2.8, time-energy column (ES)
TABLE_2_8_TE = np.array([0.0741, 0.0685, 0.1124, 0.0323, 0.1180, 0.0643, 0.1059])


@pytest.fixture(scope="module")
def cost():
    return EnergyCost()


def test_fit_2_64_reproduces_the_seeds_own_t_f_at_table_2_8():
    tf, _ = tf_fit(TABLE_2_8_TE)
    assert tf == pytest.approx(4.9087, abs=5e-4)


@pytest.mark.parametrize("model", ["fit", "settle"])
def test_t_f_gradients(model):
    traj = seed_trajectory()
    B = traj.B * np.linspace(0.8, 1.4, 7)
    f = (lambda b: tf_fit(b)) if model == "fit" else (lambda b: tf_settle(traj, b, 0.01))
    t0, g = f(B)
    for j in range(7):
        h = 1e-7 * B[j]
        e = np.zeros(7)
        e[j] = h
        num = (f(B + e)[0] - f(B - e)[0]) / (2 * h)
        assert g[j] == pytest.approx(num, rel=1e-5, abs=1e-6 * np.abs(g).max())


def test_time_energy_value_and_horizon(cost):
    te = TimeEnergy(cost, gamma=5.0, tf_model="fit")
    B = seed_trajectory().B
    E, tf = te.parts(B)
    assert E == cost.energy(B) and te.value(B) == pytest.approx(E + 5.0 * tf)
    slow = B * 0.1  # t_f(2.64) > 8 s: the energy is summed over t_f
    E_slow, tf_slow = te.parts(slow)
    assert tf_slow > 8.0
    assert te._cost_for(tf_slow).N == math.ceil(tf_slow / cost.dt - 1e-9)
    v, g = te.value_and_gradient(B * 1.3)
    assert v == pytest.approx(te.value(B * 1.3), rel=1e-12)
    with pytest.raises(ArmlabInputError, match="gamma"):
        TimeEnergy(cost, gamma=-1.0)
    with pytest.raises(ArmlabInputError, match="t_f model"):
        TimeEnergy(cost, tf_model="guess")


@pytest.mark.parametrize("method, samples", [("sobol", 16), ("morris", 4)])
def test_sensitivity_small(cost, method, samples):
    r = run_sensitivity(cost, method, samples, seed=1)
    key = r["ranking_by"]
    assert len(r["indices"][key]) == 14 and len(r["names"]) == 14
    assert r["evaluations"] == (samples * 16 if method == "sobol" else samples * 15)
    again = run_sensitivity(cost, method, samples, seed=1)
    assert again["indices"] == r["indices"]  # seeded: same numbers
    lo, hi = r["energy_range_J"]
    assert 0 < lo < hi


def test_sensitivity_bad_inputs(cost):
    with pytest.raises(ArmlabInputError, match="power of 2"):
        run_sensitivity(cost, "sobol", 24)
    with pytest.raises(ArmlabInputError, match="unknown method"):
        run_sensitivity(cost, "fast", 16)
    with pytest.raises(ArmlabInputError, match="C range"):
        problem((3.0, 2.0))


def test_seed_section_2_6_figures_are_inconsistent():
    """The seed's nominal TE 76.8108 = 36.8108 + 5 * 8 uses E = 36.81 J, not its 45.34 J;
    its "energy increases 11.14 %" divides by the new value; Table 2.9 puts the GA
    energy (36.631) beside the ES saving (19.44 %)."""
    assert 76.8108 - 5.0 * 8.0 == pytest.approx(36.8108, abs=1e-9)
    assert 45.34 + 5.0 * 8.0 != pytest.approx(76.8108, abs=1.0)
    assert 100 * (41.4273 - 36.8108) / 41.4273 == pytest.approx(11.14, abs=5e-3)
    assert 100 * (41.4273 - 36.8108) / 36.8108 == pytest.approx(12.54, abs=5e-3)
    assert 100 * (45.34 - 36.631) / 45.34 == pytest.approx(19.21, abs=5e-3)  # not 19.44
    assert 100 * (45.34 - 41.4273) / 45.34 == pytest.approx(8.63, abs=5e-3)
