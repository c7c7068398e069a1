"""Extremum seeking (2.26)-(2.30): design checks, the averaged-loop gain limit, a quadratic
with a known minimizer, projection, gain adaptation, determinism, and the energy map."""

import math

import numpy as np
import pytest

from armlab.diagrams.extremum_seeking import make_es_diagram
from armlab.simulation.extremum_seeking import run_es
from armlab.errors import ArmlabInputError
from armlab.optimization.extremum_seeking import (
    DEFAULT_B_FREQ,
    ODD_B_FREQ,
    PLAIN_B_FREQ,
    ESDesign,
    ExtremumSeeker,
    averaged_loop_limit,
    es_design_for,
    estimate_map_scales,
    washout_response,
)

N7 = 7
LO, HI = np.full(N7, 0.0), np.full(N7, 100.0)
B_STAR = np.array([40.0, 55.0, 60.0, 35.0, 50.0, 65.0, 45.0])
H_DIAG = np.array([1.0, 2.0, 0.5, 1.0, 1.5, 1.0, 2.0]) * 1e-2
B_START = np.full(N7, 50.0)


def quadratic(B):
    return 3.0 + 0.5 * float(np.sum(H_DIAG * (B - B_STAR) ** 2))


def design(**kw):
    base = dict(lower=LO, upper=HI, B0=B_START, a=1.0, b=DEFAULT_B_FREQ, h=0.5, gain=1.0)
    base.update(kw)
    return ESDesign(**base)


def averaged_design(fn=quadratic, a=1.0, **kw):
    scales = estimate_map_scales(fn, B_START, LO, HI, a, "linear")
    return es_design_for(B_START, LO, HI, scales, a=a, coordinates="linear", **kw)


@pytest.mark.parametrize("b, window", [(ODD_B_FREQ, 32), (PLAIN_B_FREQ, 100)])
@pytest.mark.parametrize("projection", ["probe", "center"])
def test_default_phases_satisfy_theorem_1_with_margin(b, window, projection):
    d = design(b=b, projection=projection)
    W = washout_response(np.pi * np.array(b), 0.5)
    assert np.allclose(d.re_phase, np.abs(W)) and np.all(d.re_phase > 0)
    assert d.window == window  # common period of the dithers
    if b is ODD_B_FREQ or projection == "center":
        assert d.warnings == []
    assert DEFAULT_B_FREQ == ODD_B_FREQ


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
    (dict(coordinates="log"), "must be > 0 in log coordinates"),
    (dict(coordinates="polar"), "coordinates"),
    (dict(projection="reflect"), "projection"),
    (dict(slew=0.0), "rate limit"),
    (dict(adapt=(0.9, 0.5)), "adaptation"),
])
def test_bad_designs_are_rejected_when_built(kw, needle):
    with pytest.raises(ArmlabInputError, match=needle.replace("[", r"\[").replace("]", r"\]")):
        design(**kw)


def test_intermodulation_coincidences_are_reported():
    d = design(b=[0.1, 0.2, 0.3, 0.45, 0.55, 0.65, 0.75], projection="center")  # 0.1 + 0.2
    assert any("omega[2] = omega[0] + omega[1]" in w for w in d.warnings)
    # a clipped probe is a rectified cosine: its even harmonics, 4 x 0.1 = 0.4 here
    d = design(b=[0.1, 0.25, 0.4, 0.45, 0.55, 0.65, 0.75], projection="probe")
    assert any("omega[2] = 4 omega[0]" in w for w in d.warnings)


@pytest.mark.parametrize("P", [1, 2, 8, 32, 100])
def test_averaged_loop_limit_is_the_stability_boundary(P):
    """x(l+1) = x(l) - (mu/P) sum_{m<P} x(l-m): stable just below mu_max, not just above."""
    mu_max = averaged_loop_limit(P, "period")

    def radius(mu):
        c = np.full(P + 1, mu / P)
        c[0] = 1.0
        c[1] -= 1.0
        return np.max(np.abs(np.roots(c)))

    assert radius(mu_max * 0.999) < 1.0 < radius(mu_max * 1.001)
    assert averaged_loop_limit(P, "none") == 2.0


def test_map_scales_are_exact_on_a_quadratic():
    s = estimate_map_scales(quadratic, B_START, LO, HI, 2.0, "linear")
    assert np.allclose(s.curvature, H_DIAG, rtol=1e-9)
    assert np.allclose(s.gradient, H_DIAG * (B_START - B_STAR), rtol=1e-9, atol=1e-12)
    assert s.evaluations == 2 * N7 + 1


def test_diagram_is_named_and_the_leaf_system_has_named_ports():
    built = make_es_diagram(design(), quadratic)
    es = built["es"]
    assert isinstance(es, ExtremumSeeker) and es.get_name() == "es"
    assert {es.get_output_port(i).get_name() for i in range(es.num_output_ports())} == {
        "B", "B_hat", "running_mean", "iteration"}
    assert es.get_input_port(0).get_name() == "cost"
    assert built.diagram.GetSubsystemByName("cost") is built["cost"]
    assert set(built.loggers) == {"B", "B_hat", "cost", "running_mean"}
    assert built.port_names()["outputs"] == ["B_hat"]


@pytest.mark.parametrize("scheme", ["averaged", "plain"])
def test_converges_to_the_minimizer_of_a_quadratic_within_O_a(scheme):
    a = 1.0
    if scheme == "averaged":
        d = averaged_design(a=a, tol_E=1e-9)
    else:
        grad0 = np.max(np.abs(H_DIAG * (B_START - B_STAR)))
        d = es_design_for(B_START, LO, HI, scheme="plain", gradient_scale=grad0, a=a,
                          max_iterations=20000, tol_E=1e-9)
    r = run_es(d, quadratic)
    assert r.stopped == "stopping rule"
    err = np.abs(r.B_hat - B_STAR)
    assert err.max() <= a, err  # Theorem 2: an O(|a|) neighbourhood
    # Corollary 1: the running mean of J is within O(|a|^2) of J(B*)
    assert r.history_mean[-1] - 3.0 <= 0.5 * H_DIAG.sum() * a ** 2 + 1e-3
    # one probe per iteration, plus one re-evaluation per simulator chunk (Initialize)
    assert r.iterations <= r.evaluations <= r.iterations + r.iterations // d.window + 1
    if scheme == "averaged":
        # interior minimizer: period averaging removes the beat terms, the estimate
        # converges far inside the O(a) bound and far faster than the plain scheme
        assert err.max() <= 0.05 * a and r.iterations < 1500


def test_newton_variant_converges_on_a_quadratic_and_its_frequencies_are_clean():
    from armlab.optimization.extremum_seeking import NEWTON_B_FREQ

    d = averaged_design(scheme="newton", tol_E=1e-9)
    assert d.newton and d.window == 92 and list(d.b) == list(NEWTON_B_FREQ)
    assert not any("curvature" in w for w in d.warnings)
    r = run_es(d, quadratic)
    assert r.stopped == "stopping rule" and np.abs(r.B_hat - B_STAR).max() <= 1.0
    # with the odd set (period 32) the curvature channels collide: reported
    odd = averaged_design(scheme="newton", b=ODD_B_FREQ)
    assert any("2 omega[3] = 2 omega[2]" in w for w in odd.warnings)


@pytest.mark.parametrize("projection", ["probe", "center"])
def test_projection_keeps_every_probe_in_the_box(projection):
    # the minimizer outside the box: Bhat sits on (probe) or a inside (center) the bound
    far = B_STAR + 100.0

    def J(B):
        return 0.5 * float(np.sum(H_DIAG * (B - far) ** 2))

    a = 2.0
    d = averaged_design(J, a=a, projection=projection, max_iterations=3000)
    r = run_es(d, J)
    assert np.all(r.history_B >= LO - 1e-12) and np.all(r.history_B <= HI + 1e-12)
    edge = HI if projection == "probe" else HI - a
    assert np.all(r.B_hat <= edge) and np.sum(r.B_hat == edge) == N7
    assert r.stopped == "stopping rule"


def test_rate_limit_and_adaptation_keep_a_too_large_gain_converging():
    """20 x the design gain: without the rate limit and the adaptation the estimate is
    thrown to the bounds (time-scale separation lost); with them it converges."""
    base = averaged_design(tol_E=1e-9)
    kappa = 20 * base.notes["kappa"]
    bare = averaged_design(kappa=kappa, tol_E=1e-9, max_iterations=3000)
    bare.slew, bare.adapt = None, None
    assert np.abs(run_es(bare, quadratic).B_hat - B_STAR).max() > 10.0
    r = run_es(averaged_design(kappa=kappa, tol_E=1e-9), quadratic)
    assert r.stopped == "stopping rule" and np.abs(r.B_hat - B_STAR).max() <= 1.0
    assert r.gain_adaptation["cuts"] >= 1


def test_gain_adaptation_lets_es_stop_at_a_kink():
    """A nonsmooth map (|.| terms, like the min/max of t_f in (2.63)): with a fixed gain
    the estimate keeps chattering and the stopping rule never holds; halving the gain
    when the window mean rises makes it converge, within O(a) of the kink."""
    w = np.array([1.0, 2.0, 1.5, 1.0, 0.5, 2.0, 1.0]) * 1e-2

    def J(B):
        return 1.0 + float(np.sum(w * np.abs(B - B_STAR))) + 1e-4 * float(np.sum((B - B_STAR) ** 2))

    fixed = averaged_design(J, adapt=None, max_iterations=3000)
    assert run_es(fixed, J).stopped == "iteration cap"
    r = run_es(averaged_design(J, max_iterations=3000), J)
    assert r.stopped == "stopping rule" and r.gain_adaptation["cuts"] >= 1
    assert np.abs(r.B_hat - B_STAR).max() <= 1.0
    # a decaying dither (x 0.9 per gain cut) ends with a smaller amplitude, still converged
    rd = run_es(averaged_design(J, max_iterations=3000, dither_cut=0.9), J)
    cuts = rd.gain_adaptation["cuts"]
    assert rd.stopped == "stopping rule" and cuts >= 1
    assert rd.gain_adaptation["final_dither_scale"] == pytest.approx(max(0.9 ** cuts, 0.1))
    assert np.abs(rd.B_hat - B_STAR).max() <= 1.0


def test_runs_are_deterministic():
    d = averaged_design(tol_E=1e-7)
    r1, r2 = run_es(d, quadratic), run_es(averaged_design(tol_E=1e-7), quadratic)
    assert r1.B_hat.tobytes() == r2.B_hat.tobytes()
    assert r1.history_E.tobytes() == r2.history_E.tobytes() and r1.iterations == r2.iterations


def test_iteration_cap_stops_the_run():
    r = run_es(design(max_iterations=150, tol_E=0.0), quadratic)
    assert r.iterations == 150 and r.stopped == "iteration cap"


def test_log_coordinates_dither_relative_to_B():
    d = design(lower=np.full(N7, 1.0), B0=np.full(N7, 50.0), a=0.05, coordinates="log",
               projection="probe")
    es = ExtremumSeeker(d)
    u = np.log(np.full(N7, 50.0))
    B = es.probe(u, 0)  # cos(0) = 1: every B_k is 50 e^0.05
    assert np.allclose(B, 50.0 * np.exp(0.05), rtol=1e-14)


def test_averaged_es_on_the_energy_map_reaches_the_nlp_optimum():
    """The seed's problem (2.24): the averaged ES ends within 5 mJ of SNOPT's optimum with
    the five active bounds of the KKT point (S0, S1, E1 at B_min; E0, W0 at B_max), in
    under 1000 iterations (the plain scheme takes ~6300 and stops 0.17 J above)."""
    from armlab.optimization.energy import EnergyCost
    from armlab.optimization.nlp import solve_nlp
    from armlab.optimization.trajectory import B_MAX, B_MIN, denormalize, normalize

    cost = EnergyCost()

    def fn(Bn):
        return cost.energy(denormalize(Bn))

    lo, hi = normalize(B_MIN), normalize(B_MAX)
    B0 = normalize(cost.trajectory.B)
    d = es_design_for(B0, lo, hi, estimate_map_scales(fn, B0, lo, hi, 0.05))
    r = run_es(d, fn)
    E_nlp = cost.energy(solve_nlp(cost, starts=1)["B"])
    assert r.stopped == "stopping rule" and r.iterations < 1000
    assert abs(fn(r.B_hat) - E_nlp) <= 5e-3
    assert np.allclose(r.B_hat[[0, 1, 3]], lo[[0, 1, 3]], rtol=1e-12)
    assert np.allclose(r.B_hat[[2, 4]], hi[[2, 4]], rtol=1e-12)


NOISE_J = 0.02


def _noisy_quadratic(seed):
    calls = iter(range(1 << 40))

    def fn(B):
        # noise from (seed, evaluation index) only
        return quadratic(B) + NOISE_J * np.random.default_rng([seed, next(calls)]).normal()
    return fn


def test_settling_phase_averages_the_iterates_of_a_noisy_map():
    """Additive noise 0.02 on the quadratic (window-mean tolerance of the noisy
    plant, 2 sigma sqrt(2/P)): without settling ES stops at the first pass of the
    window test; with it, it averages at least SETTLE_MIN_WINDOWS windows of uhat
    and ends nearer B* (summed over three noise seeds, by a quarter at least)."""
    from armlab.optimization.es_design import SETTLE_MIN_WINDOWS

    tol = 2 * NOISE_J * math.sqrt(2 / 32) / 3.0
    err = {}
    for settle in (False, True):
        err[settle] = 0.0
        for seed in range(3):
            fn = _noisy_quadratic(seed)
            r = run_es(averaged_design(fn, tol_E=tol, settle=settle), fn)
            assert r.stopped == "stopping rule"
            if settle:
                assert r.settling["windows_averaged"] >= SETTLE_MIN_WINDOWS
            else:
                assert r.settling is None
            err[settle] += float(np.abs(r.B_hat - B_STAR).max())
    assert err[True] < 0.75 * err[False], err


@pytest.mark.parametrize("kw, named", [({"settle_min_windows": 1}, "1"),
                                       ({"settle_min_windows": 2}, "2")])
def test_bad_settling_is_one_line(kw, named):
    with pytest.raises(ArmlabInputError) as err:
        design(settle=True, **kw)
    assert named in str(err.value) and "\n" not in str(err.value)
