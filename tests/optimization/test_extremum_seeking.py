"""Extremum seeking (2.26)-(2.30): design checks, a quadratic with a known minimizer."""

import math

import numpy as np
import pytest

from armlab.errors import ArmlabInputError
from armlab.optimization.extremum_seeking import (
    DEFAULT_B_FREQ,
    ESDesign,
    ExtremumSeeker,
    es_design_for,
    make_es_diagram,
    run_es,
    washout_response,
)

N7 = 7
LO, HI = np.full(N7, 0.0), np.full(N7, 100.0)
B_STAR = np.array([40.0, 55.0, 60.0, 35.0, 50.0, 65.0, 45.0])
H_DIAG = np.array([1.0, 2.0, 0.5, 1.0, 1.5, 1.0, 2.0]) * 1e-2


def quadratic(B):
    return 3.0 + 0.5 * float(np.sum(H_DIAG * (B - B_STAR) ** 2))


def design(**kw):
    base = dict(lower=LO, upper=HI, B0=np.full(N7, 50.0), a=1.0, b=DEFAULT_B_FREQ, h=0.5,
                gain=1.0)
    base.update(kw)
    return ESDesign(**base)


def test_default_phases_satisfy_theorem_1_with_margin():
    d = design()
    W = washout_response(np.pi * np.array(DEFAULT_B_FREQ), 0.5)
    assert np.allclose(d.re_phase, np.abs(W)) and np.all(d.re_phase > 0)
    assert d.window == 100  # common period of cos(0.02 k pi l)
    assert d.warnings == []


@pytest.mark.parametrize("kw, needle", [
    (dict(phi=[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, math.pi]), "phi[6]"),
    (dict(h=1.0), "0 < h < 1"),
    (dict(h=0.0), "0 < h < 1"),
    (dict(b=[0.36, 0.36, 0.44, 0.48, 0.54, 0.6, 0.64]), "distinct"),
    (dict(b=[0.36, 0.4, 0.44, 0.48, 0.54, 0.6, 1.0]), "b[6]"),
    (dict(a=-1.0), "a[0]"),
    (dict(gain=0.0), "gain[0]"),
    (dict(a=60.0), "does not fit"),
    (dict(B0=np.full(N7, 200.0)), "B0[0]"),
    (dict(b=[0.36, 0.4, 0.44, 0.48, 0.54, 0.6, math.pi / 5]), "rational"),
])
def test_bad_designs_are_rejected_when_built(kw, needle):
    with pytest.raises(ArmlabInputError, match=needle.replace("[", r"\[").replace("]", r"\]")):
        design(**kw)


def test_intermodulation_coincidence_is_reported():
    d = design(b=[0.1, 0.2, 0.3, 0.45, 0.55, 0.65, 0.75])  # 0.1 + 0.2 = 0.3
    assert any("omega[2] = omega[0] + omega[1]" in w for w in d.warnings)


def test_diagram_is_named_and_the_leaf_system_has_named_ports():
    diagram, parts = make_es_diagram(design(), quadratic)
    es = parts["es"]
    assert isinstance(es, ExtremumSeeker) and es.get_name() == "extremum_seeker"
    assert {es.get_output_port(i).get_name() for i in range(es.num_output_ports())} == {
        "B", "B_hat", "running_mean"}
    assert es.get_input_port(0).get_name() == "cost"
    assert diagram.GetSubsystemByName("cost") is parts["cost"]


def test_converges_to_the_minimizer_of_a_quadratic_within_O_a():
    a = 1.0
    grad0 = np.max(np.abs(H_DIAG * (50.0 - B_STAR)))
    d = es_design_for(np.full(N7, 50.0), LO, HI, grad0, a=a, max_iterations=20000,
                      tol_E=1e-9)
    r = run_es(d, quadratic)
    assert r.stopped == "stopping rule"
    err = np.abs(r.B_hat - B_STAR)
    assert err.max() <= a, err  # Theorem 2: an O(|a|) neighbourhood
    # Corollary 1: the running mean of J is within O(|a|^2) of J(B*)
    assert r.history_mean[-1] - 3.0 <= 0.5 * H_DIAG.sum() * a ** 2 + 1e-3
    # one probe per iteration, plus one re-evaluation per simulator chunk (Initialize)
    assert r.iterations <= r.evaluations <= r.iterations + r.iterations // d.window + 1


def test_projection_keeps_every_probe_in_the_box():
    # the minimizer outside the box: Bhat sits at the projected bound, probes stay inside
    far = B_STAR + 100.0
    g0 = np.max(np.abs(H_DIAG * (50.0 - far)))
    d = es_design_for(np.full(N7, 50.0), LO, HI, g0, a=2.0, max_iterations=3000)
    r = run_es(d, lambda B: 0.5 * float(np.sum(H_DIAG * (B - far) ** 2)))
    assert np.all(r.history_B >= LO - 1e-12) and np.all(r.history_B <= HI + 1e-12)
    assert np.all(r.B_hat <= HI - 2.0) and np.sum(r.B_hat == HI - 2.0) >= 5
    assert np.all(r.B_hat > 90.0)


def test_too_fast_a_gain_loses_the_time_scale_separation():
    """sigma = 0.5: the estimate is thrown to the bounds (why the default is 0.35)."""
    grad0 = np.max(np.abs(H_DIAG * (50.0 - B_STAR)))
    d = es_design_for(np.full(N7, 50.0), LO, HI, grad0, a=1.0, sigma=0.5,
                      max_iterations=3000, tol_E=1e-9)
    assert np.abs(run_es(d, quadratic).B_hat - B_STAR).max() > 10.0


def test_iteration_cap_stops_the_run():
    r = run_es(design(max_iterations=150, tol_E=0.0), quadratic)
    assert r.iterations == 150 and r.stopped == "iteration cap"
