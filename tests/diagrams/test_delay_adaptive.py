"""Adaptive delay compensation: the robot's torque report, the model
swap at the estimate's change, the identifier fed the torque that acted."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Sine

from armlab.controllers.predictor import make_predictor
from armlab.controllers.predictor_system import PredictorSystem
from armlab.diagrams.delay import make_delay_diagram
from armlab.diagrams.delay_config import DelayConfig
from armlab.errors import ArmlabInputError
from armlab.experiments.delay_run import DelayRunConfig, run_delay
from armlab.models.plant_effects import TorqueReport

T = 0.01


def test_torque_report_is_the_mean_over_the_period_that_ends_now():
    b = DiagramBuilder()
    sine = b.AddSystem(Sine(np.full(2, 3.0), np.array([7.0, 40.0]), np.zeros(2)))
    rep = b.AddSystem(TorqueReport(2, T))
    b.Connect(sine.get_output_port(0), rep.get_input_port())
    d = b.Build()
    sim = Simulator(d)
    sim.get_mutable_integrator().set_target_accuracy(1e-10)
    w = np.array([7.0, 40.0])
    for k in range(1, 30):
        sim.AdvanceTo(k * T)  # before the update of t_k
        out = rep.get_output_port().Eval(rep.GetMyContextFromRoot(sim.get_context()))
        t0, t1 = (k - 1) * T, k * T
        mean = 3.0 * (np.cos(w * t0) - np.cos(w * t1)) / (w * T)
        np.testing.assert_allclose(out, mean, rtol=0, atol=1e-7)


@pytest.fixture(scope="module")
def adaptive_built():
    return make_delay_diagram(DelayConfig.of(0.3, design="seed", adaptive="balsi",
                                          model_error=0.2, payload_kg=1.0))


def test_predictor_steps_the_scheme_of_the_estimate_it_reads(adaptive_built):
    """Fed beta, the adaptive block's step is the fixed block's on the model of beta."""
    ad = adaptive_built.handles.adaptation
    model = ad.remote_of(ad.beta_true)
    x0 = np.concatenate([adaptive_built.handles.q0, np.zeros(7)])
    u0 = model.gravity(x0[:7])
    fixed = PredictorSystem(make_predictor("rollout", model, T, 30), T, x0, u0)
    adapt = PredictorSystem(make_predictor("rollout", ad.remote_of(ad.beta0), T, 30), T, x0,
                            u0, scheme_of=lambda b: make_predictor("rollout", ad.remote_of(b),
                                                                  T, 30),
                            parameters=ad.model.p)
    x = x0 + np.r_[np.full(7, 0.01), np.full(7, 0.1)]
    out = []
    for sysm in (fixed, adapt):
        ctx = sysm.CreateDefaultContext()
        sysm.GetInputPort("measured_state").FixValue(ctx, x)
        sysm.GetInputPort("sent_torque").FixValue(ctx, u0 + 0.5)
        if sysm is adapt:
            sysm.GetInputPort("theta_hat").FixValue(ctx, ad.beta_true)
        out.append(sysm.GetOutputPort("predicted_state").Eval(ctx))
    np.testing.assert_allclose(out[1], out[0], rtol=0, atol=1e-12)


def test_exact_adaptive_model_is_the_plain_loop_without_unknowns():
    """No error, no payload: the base-parameter model at the true values is the URDF's."""
    plain = run_delay(DelayRunConfig(DelayConfig.of(0.5))).record
    exact = run_delay(DelayRunConfig(DelayConfig.of(0.5, adaptive="exact"))).record
    np.testing.assert_allclose(exact["max_abs_error_rad"], plain["max_abs_error_rad"],
                               rtol=1e-6)
    assert exact["base_parameters"] == 43


def _drake_torques(cfg, payload_mass=None, gravity=True):
    """Drake's inverse dynamics of the delay loop's plant on the held-out path states,
    the payload's mass replaced when given; the independent route to the torque."""
    from pydrake.multibody.tree import MultibodyForces

    from armlab.scoring.torque_prediction import held_out_states

    built = make_delay_diagram(cfg)
    plant, ad = built.plant, built.handles.adaptation
    ctx = plant.CreateDefaultContext()
    if payload_mass is not None:
        plant.GetBodyByName("payload").SetMass(ctx, payload_mass)
    states, _ = held_out_states(built.handles.path, ad.model, cfg.seed)
    out = []
    for q, v, a in zip(*states):
        plant.SetPositions(ctx, q)
        plant.SetVelocities(ctx, v)
        f = MultibodyForces(plant)
        if gravity:
            plant.CalcForceElementsContribution(ctx, f)
        out.append(plant.CalcInverseDynamics(ctx, a, f) + ad.model.known_torque(q, v))
    return np.array(out)


@pytest.mark.parametrize("design", ["seed", "robust"])
def test_exact_model_against_the_plant_with_its_payload(design):
    """+20 % links, 1.5 kg: "exact" holds the plant's base parameters. Without a local
    loop it predicts Drake's torque of the plant with the payload body to round-off.
    Behind the loop its parameters are the robot's own (no payload: the observer takes
    the payload's weight), so against the plant it misses exactly the payload's
    inertial torque, computed here through Drake with the payload's mass set to 0."""
    cfg = DelayConfig.of(0.3, design=design, adaptive="exact", model_error=0.2,
                      payload_kg=1.5)
    r = run_delay(DelayRunConfig(cfg, duration=0.5)).record
    looped = design == "robust"
    truth = _drake_torques(cfg, gravity=not looped)
    assert r["torque_rms_Nm"] == pytest.approx(np.sqrt(np.mean(truth ** 2)), rel=1e-12)
    if not looped:
        assert r["torque_prediction_rel"] < 1e-9
        return
    bare = _drake_torques(cfg, payload_mass=0.0, gravity=False)
    assert r["torque_prediction_rms_Nm"] == pytest.approx(
        np.sqrt(np.mean((truth - bare) ** 2)), rel=1e-9)
    assert r["torque_prediction_rel_presented"] < 1e-12


def test_identifier_fed_the_delayed_torque_learns_the_payload():
    """D = 1 s, +20 % links, 1 kg unknown: the held arm and the first second of motion
    identify the arm; the torque prediction on held-out path states, relative to the
    identified part of the torque, falls below 0.5 % and a hundredfold below the initial
    model's (4.5 %). A torque paired with the wrong state increment (the command sent
    now, not the one acting) could not do this."""
    r = run_delay(DelayRunConfig(DelayConfig.of(1.0, adaptive="balsi", model_error=0.2,
                                             payload_kg=1.0), duration=2.0)).record
    assert r["torque_prediction_rel"] < 0.01 * r["torque_prediction_rel_initial"]
    assert r["torque_prediction_rel"] < 0.005
    assert r["trigger_times_s"][0] == pytest.approx(0.25)
    assert len(r["trigger_times_s"]) >= 2


@pytest.mark.parametrize("urdf", [
    "examples/data/lab6.urdf",
    pytest.param("tests/data/six_dof_arm.urdf", marks=pytest.mark.xfail(
        strict=True, reason="3.2 % of the identified torque of the arm the loop presents "
                            "after 2 s (20 % initially): not yet within 1 %")),
    "tests/data/pendulum.urdf", "tests/data/virtual_link_arm.urdf"])
def test_adaptive_predictor_runs_on_any_serial_arm(urdf):
    """The trigger's forms follow the arm's joints (1 to 6 here, not Baxter's 7), and an
    idealized URDF's or a massless link's Theta is not empty; the identifier learns the
    arm the local loop presents to within 1 % of its identified torque (the payload's
    weight is the robot observer's; its inertia is not in that model)."""
    from pathlib import Path

    from armlab.models.options import ModelOptions

    opts = ModelOptions(urdf=Path(__file__).resolve().parents[2] / urdf)
    r = run_delay(DelayRunConfig(DelayConfig.of(0.5, design="robust", adaptive="balsi",
                                             model_error=0.2, payload_kg=0.5,
                                             options=opts), duration=2.0)).record
    # 2 s ends before the tail window [D + 3 s, end]: the run completes, unscored
    assert r["stop_reason"]["kind"] == "time_limit"
    assert r["base_parameters"] > 0 and len(r["trigger_times_s"]) >= 2
    assert r["torque_prediction_rel_presented"] < 0.01


@pytest.mark.parametrize("bad, named", [
    (dict(adaptive="kalman"), "kalman"), (dict(adaptive="balsi", design="impedance"),
                                          "impedance"),
    (dict(adaptive="balsi", predictor="integral"), "integral"),
    (dict(adaptive="balsi", adaptive_period=0.0), "0.0")])
def test_bad_adaptive_settings(bad, named):
    with pytest.raises(ArmlabInputError, match=named):
        DelayConfig.of(1.0, **bad)
