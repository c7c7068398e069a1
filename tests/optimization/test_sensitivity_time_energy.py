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
    assert te.cost_for(tf_slow).N == math.ceil(tf_slow / cost.dt - 1e-9)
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
    """The seed's figures as armlab records them (SEED_FIGURES, printed beside ours in
    the report) carry the inconsistency the report states: the nominal cost (2.63) of
    76.8108 = E + gamma t_f at t_f = 8 s needs E = 36.81 J, not the nominal 45.34 J;
    its "energy increases 11.14 %" divides by the new value; Table 2.9 puts the GA
    energy beside the ES saving."""
    from armlab.optimization.results import SEED_FIGURES

    te, E0 = SEED_FIGURES["time_energy"], SEED_FIGURES["nominal_energy_J"]
    implied_E = te["cost_nominal"] - te["gamma"] * 8.0
    assert implied_E == pytest.approx(36.8108, abs=1e-9)
    assert abs(implied_E - E0) > 8.0
    rise = te["energy_J"] - implied_E
    assert 100 * rise / te["energy_J"] == pytest.approx(11.14, abs=5e-3)  # the printed %
    assert 100 * rise / implied_E == pytest.approx(12.54, abs=5e-3)       # the right one
    ga, es = SEED_FIGURES["ga"], SEED_FIGURES["es"]
    assert 100 * (E0 - ga["energy_J"]) / E0 == pytest.approx(ga["saving_pct"], abs=5e-3)
    assert 100 * (E0 - ga["energy_J"]) / E0 != pytest.approx(es["saving_pct"], abs=0.1)
