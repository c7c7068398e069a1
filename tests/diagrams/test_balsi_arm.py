"""BaLSI on the 7-DOF Baxter arm: short closed loops (default) and the targets (slow)."""

import numpy as np
import pytest

from armlab.diagrams.balsi_arm import (
    IDENTIFIERS,
    arm_model,
    comparison_table,
    make_arm_balsi_diagram,
    make_simulator,
    run_arm_case,
    true_and_initial,
)
from armlab.diagrams.balsi_arm_cases import make_arm_case, parameter_box
from armlab.diagrams.simulate import run_simulation
from armlab.errors import ArmlabInputError

TWO_LINK_KEYS = ("case", "identifier", "status", "t_end_s", "divergence_reason", "wall_s",
                 "realtime_factor", "p", "theta_true", "theta_hat_0", "theta_hat_final",
                 "theta_error_final", "trigger_times_s", "trigger_reasons", "update_laws",
                 "update_ms", "switches", "switch_rtol", "final_error_norm",
                 "final_position_error_norm", "final_rate_error_norm", "error_norm_at_s",
                 "max_error_norm", "settle_time_s", "settle_tol", "torque_peak_nm",
                 "seed_first_trigger_s", "samples")


def test_truth_and_initial_model_are_in_the_box():
    model, _ = arm_model()
    case = make_arm_case("pick-place")
    beta_true, beta0 = true_and_initial(case, model)
    lo, hi = parameter_box(model)
    assert np.all(lo < beta_true) and np.all(beta_true < hi)
    assert np.all(lo < beta0) and np.all(beta0 < hi)
    assert not np.allclose(beta_true, beta0)


def test_short_closed_loop_identifies_and_keeps_the_estimate_piecewise_constant():
    case = make_arm_case("pick-place", duration=0.5)
    run = run_arm_case(case, "balsi")
    s = run.summary
    assert set(TWO_LINK_KEYS) <= set(s)
    assert {"base_parameters", "torque_prediction_rms_Nm", "torque_rms_Nm"} <= set(s)
    assert s["status"] == "ok" and s["base_parameters"] == 43
    assert len(s["trigger_times_s"]) >= 1
    # the estimate moves only at the events (one sample of latency)
    jumps = np.flatnonzero(np.any(np.diff(run.theta_hat, axis=0) != 0, axis=1))
    event_samples = {int(round(t / case.period)) for t in s["trigger_times_s"]}
    assert {int(j) for j in jumps} <= {k for e in event_samples for k in (e - 1, e, e + 1)}
    # identification helps: the torque prediction improves tenfold in half a second
    assert s["torque_prediction_rms_Nm"] < 0.1 * s["torque_prediction_rms_initial_Nm"]


def test_quadrature_makes_the_identity_hold_to_the_integrators_accuracy():
    case = make_arm_case("pick-place", duration=1.0)
    built = make_arm_balsi_diagram(case, "balsi")
    sim = make_simulator(built, case)
    out, sim = run_simulation(built.diagram, 1.0, simulator=sim)
    ident = built["identifier"]
    G, Z, W = ident.gram(ident.GetMyContextFromRoot(sim.get_context()))
    beta_s = ident.internal(built.handles["beta_true"])
    r = Z - G @ beta_s
    assert np.linalg.norm(r) <= 5e-8 * np.linalg.norm(Z)
    lam, U = np.linalg.eigh(G)
    kept = lam > case.rank_rtol * lam[-1]
    # error each kept direction would carry, relative to |beta_s|
    assert np.max(np.abs(U.T @ r)[kept] / lam[kept]) <= 1e-5 * np.linalg.norm(beta_s)


@pytest.mark.parametrize("identifier", ["none", "exact", "slotine-li"])
def test_other_identifiers_run(identifier):
    s = run_arm_case(make_arm_case("pick-place", duration=0.3), identifier).summary
    assert s["status"] == "ok" and s["trigger_times_s"] == []
    if identifier == "exact":
        assert s["torque_prediction_rms_Nm"] < 1e-9 * s["torque_rms_Nm"]
    if identifier == "none":
        assert s["torque_prediction_rms_Nm"] == s["torque_prediction_rms_initial_Nm"]


@pytest.mark.parametrize("kwargs,match", [
    (dict(payload_kg=-1.0), "payload mass must be >= 0"),
    (dict(payload_kg=4.0), "outside the identifier's box"),
    (dict(payload_com=(0.0, 0.0, 0.6)), "outside the box"),
    (dict(model_error=0.8), "model error"),
    (dict(T=0.0), "T must be"),
    (dict(quadrature="gauss"), "quadrature"),
])
def test_bad_case_is_one_line(kwargs, match):
    name = kwargs.pop("name", "pick-place")
    with pytest.raises(ArmlabInputError, match=match) as info:
        make_arm_case(name, **kwargs)
    assert "\n" not in str(info.value)


def test_unknown_case():
    with pytest.raises(ArmlabInputError, match="unknown case"):
        make_arm_case("juggling")


@pytest.mark.slow
@pytest.mark.parametrize("name", ["pick-place", "energy-optimal"])
def test_targets_plus_30_percent_and_1_kg(name):
    """Issue 12: +30 % link masses and 1 kg: status ok, tracking over the last 2 s within
    2x the exact model's; torque prediction <= 1 % of the rms torque after the second
    event (pick-and-place) / third event (energy-optimal: the second comes 20 ms in,
    README)."""
    case = make_arm_case(name)
    res = {i: run_arm_case(case, i).summary for i in IDENTIFIERS}
    print(comparison_table(res))
    b, ex = res["balsi"], res["exact"]
    assert b["status"] == "ok"
    assert b["tracking_error_last_2s_rad"] <= 2.0 * ex["tracking_error_last_2s_rad"]
    k = 1 if name == "pick-place" else 2
    assert b["torque_prediction_rms_after_event_Nm"][k] <= 0.01 * b["torque_rms_Nm"]
    # the update's speed (target 20 ms) is measured by `armlab bench balsi --arm baxter`,
    # not asserted here: a timed assertion fails on a loaded machine, not on slow code
    assert b["torque_prediction_rms_Nm"] < 1e-3 * res["none"]["torque_prediction_rms_Nm"]


@pytest.mark.slow
@pytest.mark.parametrize("name", ["pick-place", "energy-optimal"])
@pytest.mark.parametrize("payload,error,com", [(0.5, -0.3, None), (1.0, -0.3, None),
                                               (2.0, -0.3, (0.1, 0.1, 0.1)),
                                               (2.0, 0.3, (0.05, 0.05, 0.1))])
def test_whole_region_of_link_errors_and_payloads_holds(name, payload, error, com):
    """Inside Build 2's region (link masses +-30 %, an unknown payload), not only at its
    +30 %, 1 kg point: BaLSI stays ok and tracks within 2x the exact model over the
    last 2 s. (With T = 2 s the first case fell before the first period event.)"""
    case = make_arm_case(name, payload_kg=payload, model_error=error, payload_com=com)
    b = run_arm_case(case, "balsi").summary
    ex = run_arm_case(case, "exact").summary
    assert b["status"] == "ok", b["divergence_reason"]
    assert b["tracking_error_last_2s_rad"] <= 2.0 * ex["tracking_error_last_2s_rad"]
    assert b["torque_prediction_rms_Nm"] <= 0.01 * b["torque_rms_Nm"]


OTHER_ARMS = {
    "lab6": dict(urdf="examples/data/lab6.urdf"),
    "six_dof": dict(urdf="tests/data/six_dof_arm.urdf"),
    "iiwa_like": dict(urdf="tests/data/iiwa_like_arm.urdf"),
    "pendulum": dict(urdf="tests/data/pendulum.urdf"),
    "virtual_link": dict(urdf="tests/data/virtual_link_arm.urdf"),
}


@pytest.mark.parametrize("arm", sorted(OTHER_ARMS))
def test_any_serial_arm_identifies_its_payload_and_tracks_like_the_exact_model(arm):
    """Pick-place on the generic joint-space path, payload at the chain's end effector;
    idealized URDFs (diagonal inertias) get a non-empty Theta (parameter_box)."""
    from pathlib import Path

    from armlab.models.options import ModelOptions

    root = Path(__file__).resolve().parents[2]
    opts = ModelOptions(urdf=root / OTHER_ARMS[arm]["urdf"])
    case = make_arm_case("pick-place", payload_kg=0.5, model_error=0.2)
    model, dyn = arm_model(opts)
    lo, hi = parameter_box(model, dyn.chain.end_effectors[0])
    assert np.all(hi - lo > 0)
    runs = {ident: run_arm_case(case, ident, opts).summary for ident in ("balsi", "exact")}
    s, exact = runs["balsi"], runs["exact"]
    assert s["status"] == "ok" and exact["status"] == "ok"
    assert s["base_parameters"] == model.p
    assert len(s["trigger_times_s"]) >= 2
    assert s["torque_prediction_rms_Nm"] <= 0.01 * s["torque_rms_Nm"]
    assert s["tracking_error_last_2s_rad"] <= 2.0 * exact["tracking_error_last_2s_rad"]


def test_energy_optimal_case_on_another_arm_is_one_line():
    from pathlib import Path

    from armlab.models.options import ModelOptions

    lab6 = Path(__file__).resolve().parents[2] / OTHER_ARMS["lab6"]["urdf"]
    with pytest.raises(ArmlabInputError, match="S-curve .* another arm"):
        make_arm_balsi_diagram(make_arm_case("energy-optimal"), "balsi",
                               ModelOptions(urdf=lab6))
