"""BaLSI on the 7-DOF Baxter arm: short closed loops (default) and the targets (slow)."""

import numpy as np
import pytest

from armlab.diagrams.balsi_arm import (
    IDENTIFIERS,
    arm_model,
    make_arm_balsi_diagram,
    true_and_initial,
)
from armlab.experiments.balsi_arm import make_simulator, run_arm_case
from armlab.scoring.balsi_arm import comparison_table
from armlab.diagrams.balsi_arm_cases import make_arm_case, parameter_box, rank_rtol
from armlab.diagrams.balsi_scale import arm_scale
from armlab.simulation.simulate import run_simulation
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
    case = make_arm_case("pick-place", duration=1.05)
    run = run_arm_case(case, "balsi")
    s = run.summary
    assert set(TWO_LINK_KEYS) <= set(s)
    assert {"base_parameters", "torque_prediction_rms_Nm", "torque_rms_Nm",
            "identified_torque_rms_Nm", "torque_prediction_rel",
            "torque_prediction_rel_after_event"} <= set(s)
    assert s["status"] == "ok" and s["base_parameters"] == 43
    assert len(s["trigger_times_s"]) >= 1
    # the estimate moves only at the events (one sample of latency)
    jumps = np.flatnonzero(np.any(np.diff(run.theta_hat, axis=0) != 0, axis=1))
    event_samples = {int(round(t / case.period)) for t in s["trigger_times_s"]}
    assert {int(j) for j in jumps} <= {k for e in event_samples for k in (e - 1, e, e + 1)}
    # identification helps: the torque prediction improves tenfold by the third event
    # (1.01 s: the gate keeps the first events' estimates to what their data determine)
    assert s["torque_prediction_rel"] < 0.1 * s["torque_prediction_rel_initial"]
    # the identifier's own bound: one per event, complete exactly when it is <= 1 %,
    # and never below the truth-based prediction (it bounds it)
    bounds, rel = s["predicted_bound_rel"], s["torque_prediction_rel_after_event"]
    assert len(bounds) == len(s["complete"]) == len(rel)
    for b, c, r in zip(bounds, s["complete"], rel):
        assert c == (b is not None and b <= 0.01)
        assert b is None or r <= b


def test_quadrature_makes_the_identity_hold_to_the_integrators_accuracy():
    case = make_arm_case("pick-place", duration=1.0)
    built = make_arm_balsi_diagram(case, "balsi")
    sim = make_simulator(built, case)
    out, sim = run_simulation(built.diagram, 1.0, simulator=sim)
    ident = built["identifier"]
    G, Z, W = ident.gram(ident.GetMyContextFromRoot(sim.get_context()))
    beta_s = ident.internal(built.handles.beta_true)
    r = Z - G @ beta_s
    assert np.linalg.norm(r) <= 5e-8 * np.linalg.norm(Z)
    lam, U = np.linalg.eigh(G)
    kept = lam > rank_rtol(case, G.shape[0]) * lam[-1]
    # the gate's bound on the error each resolved direction carries, from the batch's
    # own residual (armlab.controllers.balsi_ldp), holds against the true parameters
    S, m = ident.acc.residual(ident.accumulator(ident.GetMyContextFromRoot(sim.get_context())))
    r_k = int(kept.sum())
    fit = (max(S - np.sum((U.T @ Z)[kept] ** 2 / lam[kept]), 0.0)
           + m * np.finfo(float).eps * S) / (2 * W) * m / (m - r_k)
    eps = np.sqrt(2 * W * max(fit, 0.0) / lam[kept])
    assert np.all(np.abs(U.T @ r)[kept] / lam[kept] <= eps)


@pytest.mark.parametrize("identifier", ["none", "exact", "slotine-li"])
def test_other_identifiers_run(identifier):
    s = run_arm_case(make_arm_case("pick-place", duration=0.3), identifier).summary
    # 0.3 s: the run completes (its tracking is not judged here)
    assert s["stop_reason"]["kind"] == "time_limit" and s["trigger_times_s"] == []


def _drake_torques(built, states, mass_factor=None):
    """Inverse dynamics of a fresh context of the run's plant (gravity, payload), with
    every arm body's mass (and so its inertia) scaled by ``mass_factor`` and the payload
    removed when given, plus the spring; an independent route to the torque."""
    from pydrake.multibody.tree import MultibodyForces

    plant, model = built.plant, built.handles.model
    ctx = plant.CreateDefaultContext()
    if mass_factor is not None:
        arm = plant.GetBodyByName("payload").model_instance()
        for i in plant.GetBodyIndices(arm):
            body = plant.get_body(i)
            if body.name() == "payload":
                body.SetMass(ctx, 0.0)
            elif body.default_mass() > 0:
                body.SetMass(ctx, mass_factor * body.default_mass())
    out = []
    for q, v, a in zip(*states):
        plant.SetPositions(ctx, q)
        plant.SetVelocities(ctx, v)
        f = MultibodyForces(plant)
        plant.CalcForceElementsContribution(ctx, f)
        out.append(plant.CalcInverseDynamics(ctx, a, f) + model.known_torque(q, v))
    return np.array(out)


@pytest.mark.parametrize("identifier", ["none", "exact"])
def test_fixed_models_predict_what_drake_says_they_do(identifier):
    """"exact" predicts the plant's own torque (Drake's inverse dynamics with the
    payload body) to round-off; "none" keeps the error of the wrong model computed
    through Drake with every link's mass scaled by 1 + model_error and no payload,
    not through the regressor or its parameters."""
    from armlab.scoring.torque_prediction import held_out_states

    case = make_arm_case("pick-place", duration=0.2, payload_kg=1.2,
                         payload_com=(0.02, -0.03, 0.05), model_error=0.25)
    built = make_arm_balsi_diagram(case, identifier)
    s = run_arm_case(case, identifier).summary
    states, _ = held_out_states(built.handles.path, built.handles.model, case.seed)
    truth = _drake_torques(built, states)
    assert s["torque_rms_Nm"] == pytest.approx(np.sqrt(np.mean(truth ** 2)), rel=1e-12)
    if identifier == "exact":
        assert s["torque_prediction_rel"] < 1e-9
        return
    wrong = _drake_torques(built, states, mass_factor=1.0 + case.model_error)
    rms = np.sqrt(np.mean((wrong - truth) ** 2))
    assert s["torque_prediction_rms_Nm"] == pytest.approx(rms, rel=1e-9)
    assert s["torque_prediction_rel"] > 0.05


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
    """+30 % link masses and 1 kg: status ok, tracking over the last 2 s within 2x the
    exact model's, and the final model a thousand times better than the initial one
    (prediction relative to the identified part of the torque)."""
    case = make_arm_case(name)
    res = {i: run_arm_case(case, i).summary for i in IDENTIFIERS}
    print(comparison_table(res))
    b, ex = res["balsi"], res["exact"]
    assert b["status"] == "ok"
    assert b["tracking_error_last_2s_rad"] <= 2.0 * ex["tracking_error_last_2s_rad"]
    # the update's speed (target 20 ms) is measured by `armlab bench balsi --arm baxter`,
    # not asserted here: a timed assertion fails on a loaded machine, not on slow code
    assert b["torque_prediction_rel"] < 1e-3 * res["none"]["torque_prediction_rel"]


@pytest.mark.slow
def test_seeded_region_sample_never_diverges_and_learns_the_torque():
    """Seeded random points of +-35 % link masses x 0-2 kg x centres of mass within
    0.1 m, both paths, plus the points where earlier first estimates failed
    (armlab.experiments.balsi_region): no run diverges; the first estimate the gate
    lets through predicts the plant's torque, relative to the identified part, within
    1 %; every run's identifier declares an estimate complete (its own bound along the
    path <= 1 %), and there the truth-based prediction is <= 1 % and within the bound
    (the bound is sound there)."""
    from armlab.experiments.balsi_region import TARGET_REL, region_table, run_region

    res = run_region(points=7, seed=11)
    print(region_table(res))
    assert res["diverged"] == 0
    rows = res["rows"]
    for r in rows:
        assert r["first_estimate_rel"] is not None and r["first_estimate_rel"] <= TARGET_REL, r
        assert r["first_complete_event"] is not None, r
        assert r["rel_after_first_complete"] <= TARGET_REL, r
        k = r["first_complete_event"] - 1
        assert r["rel_after_event"][k] <= r["predicted_bound_rel"][k], r


_REGION_POINTS = [(name, payload, error, com)
                  for payload, error, com in [(0.5, -0.3, None), (1.0, -0.3, None),
                                              (2.0, -0.3, (0.1, 0.1, 0.1)),
                                              (2.0, 0.3, (0.05, 0.05, 0.1))]
                  for name in ("pick-place", "energy-optimal")]


@pytest.mark.slow
@pytest.mark.parametrize("name,payload,error,com", _REGION_POINTS)
def test_whole_region_of_link_errors_and_payloads_holds(name, payload, error, com):
    """Inside the region (link masses +-30 %, an unknown payload), not only at its
    +30 %, 1 kg point: BaLSI stays ok and tracks within 2x the exact model over the
    last 2 s. (With T = 2 s the first case fell before the first period event.)"""
    case = make_arm_case(name, payload_kg=payload, model_error=error, payload_com=com)
    b = run_arm_case(case, "balsi").summary
    ex = run_arm_case(case, "exact").summary
    assert b["status"] == "ok", b["divergence_reason"]
    assert b["tracking_error_last_2s_rad"] <= 2.0 * ex["tracking_error_last_2s_rad"]
    assert b["torque_prediction_rel"] <= 0.01


OTHER_ARMS = {
    "lab6": dict(urdf="examples/data/lab6.urdf"),
    "six_dof": dict(urdf="tests/data/six_dof_arm.urdf"),
    "iiwa_like": dict(urdf="tests/data/iiwa_like_arm.urdf"),
    "pendulum": dict(urdf="tests/data/pendulum.urdf"),
    "virtual_link": dict(urdf="tests/data/virtual_link_arm.urdf"),
}


@pytest.mark.parametrize("arm", sorted(OTHER_ARMS))
def test_any_serial_arm_identifies_its_payload_and_tracks_like_the_exact_model(arm):
    """Pick-place on the generic joint-space path, the arm's default payload (sized to
    the arm, armlab.diagrams.balsi_scale) at the chain's end effector; idealized URDFs
    (diagonal inertias) get a non-empty Theta (parameter_box)."""
    from pathlib import Path

    from armlab.models.options import ModelOptions

    root = Path(__file__).resolve().parents[2]
    opts = ModelOptions(urdf=root / OTHER_ARMS[arm]["urdf"])
    case = make_arm_case("pick-place", model_error=0.2)
    model, dyn = arm_model(opts)
    lo, hi = parameter_box(model, dyn.chain.end_effectors[0], arm_scale(model))
    assert np.all(hi - lo > 0)
    runs = {ident: run_arm_case(case, ident, opts).summary for ident in ("balsi", "exact")}
    s, exact = runs["balsi"], runs["exact"]
    assert s["status"] == "ok" and exact["status"] == "ok"
    assert s["base_parameters"] == model.p
    assert len(s["trigger_times_s"]) >= 2
    assert s["torque_prediction_rel"] <= 0.01
    assert s["tracking_error_last_2s_rad"] <= 2.0 * exact["tracking_error_last_2s_rad"]


def test_energy_optimal_case_on_another_arm_is_one_line():
    from pathlib import Path

    from armlab.models.options import ModelOptions

    lab6 = Path(__file__).resolve().parents[2] / OTHER_ARMS["lab6"]["urdf"]
    with pytest.raises(ArmlabInputError, match="S-curve .* another arm"):
        make_arm_balsi_diagram(make_arm_case("energy-optimal"), "balsi",
                               ModelOptions(urdf=lab6))


def test_region_points_are_seeded_inside_the_region_named_first():
    from armlab.experiments.balsi_region import (
        COM_M,
        MODEL_ERROR,
        NAMED_POINTS,
        PAYLOAD_KG,
        region_points,
    )

    a, b, c = region_points(4, 5), region_points(4, 5), region_points(4, 6)
    assert a == b and a != c
    k = len(NAMED_POINTS)
    assert [(p["case"], p["model_error"], p["payload_kg"]) for p in a[:k]] == list(NAMED_POINTS)
    rand = a[k:]
    assert len(rand) == 8 and [p["case"] for p in rand[:2]] == ["pick-place", "energy-optimal"]
    for p in rand:
        assert MODEL_ERROR[0] <= p["model_error"] <= MODEL_ERROR[1]
        assert PAYLOAD_KG[0] <= p["payload_kg"] <= PAYLOAD_KG[1]
        assert max(abs(x) for x in p["payload_com"]) <= COM_M
    with pytest.raises(ArmlabInputError, match="juggling"):
        region_points(2, 0, cases=("juggling",))
