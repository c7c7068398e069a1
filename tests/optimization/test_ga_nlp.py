"""GA (DEAP, one population and islands) and the MathematicalProgram reference."""

import numpy as np
import pytest

from armlab.optimization.energy import EnergyCost
from armlab.optimization.ga import run_ga_core
from armlab.optimization.nlp import effort_peaks, limit_bounds, solve_nlp
from armlab.optimization.trajectory import B_MAX, B_MIN


@pytest.fixture(scope="module")
def cost():
    return EnergyCost()


@pytest.mark.parametrize("islands, generations", [(1, 6), (4, 21)])
def test_ga_is_deterministic_for_1_and_2_workers(cost, islands, generations):
    runs = [run_ga_core(cost, seed=3, population=24, generations=generations, islands=islands,
                        workers=w) for w in (1, 2)]
    assert np.array_equal(runs[0]["B"], runs[1]["B"])
    assert np.array_equal(runs[0]["best_history"], runs[1]["best_history"])
    assert runs[0]["evaluations"] == runs[1]["evaluations"]
    other = run_ga_core(cost, seed=4, population=24, generations=generations, islands=islands)
    assert not np.array_equal(other["B"], runs[0]["B"])


def test_ga_improves_monotonically_and_stays_in_bounds(cost):
    r = run_ga_core(cost, seed=0, population=40, generations=15)
    assert np.all(np.diff(r["best_history"]) <= 0)  # elitism
    assert np.all(r["B"] >= B_MIN) and np.all(r["B"] <= B_MAX)
    assert r["energy_J"] == cost.energy(r["B"])
    assert r["energy_J"] < cost.energy(cost.trajectory.B)


def test_nlp_solution_satisfies_the_kkt_conditions_of_the_box(cost):
    r = solve_nlp(cost, seed=0, starts=1, solver="snopt")
    B = r["B"]
    _, g = cost.gradient(B)
    gn = g * 1e-4  # per normalized unit
    at_lo = np.isclose(B, B_MIN, rtol=1e-9)
    at_hi = np.isclose(B, B_MAX, rtol=1e-9)
    free = ~(at_lo | at_hi)
    assert np.all(gn[at_lo] >= 0) and np.all(gn[at_hi] <= 0)
    assert np.all(np.abs(gn[free]) <= 1e-3 * np.abs(gn).max())  # SNOPT tolerance
    assert r["runs"][0]["success"]


def test_effort_constraint_gradient_is_exact(cost):
    B = np.random.default_rng(0).uniform(B_MIN, B_MAX)
    val, jac = effort_peaks(cost, B)
    for j in range(7):
        h = 1e-6 * B[j]
        e = np.zeros(7)
        e[j] = h
        num = (effort_peaks(cost, B + e)[0] - effort_peaks(cost, B - e)[0]) / (2 * h) * 1e-4
        assert np.allclose(jac[:, j], num, rtol=1e-4, atol=1e-9)


def test_B_max_is_far_inside_the_urdf_limits(cost):
    lb = limit_bounds(cost)
    assert np.all(np.array(lb["B_velocity_limit"]) > 5 * B_MAX)
    assert cost.report(B_MAX).limit_violations == []
