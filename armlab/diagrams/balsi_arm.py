"""BaLSI on the 7-DOF Baxter arm (or any serial arm): the closed loop, one runner, and
the comparison. The payload hangs from the chain's end effector (Baxter: the gripper).

``make_arm_balsi_diagram(case, identifier)`` wires::

    desired path --> controller (100 Hz, ZOH) --torque--> MultibodyPlant (+ payload) <- S1 spring
                        ^ theta_hat                         | state
                        +--- identifier <-- applied torque, state, desired

with ``identifier`` one of

* ``"balsi"``: (4.41) on the base-parameter model + :class:`ChainBalsiIdentifier`;
* ``"none"``: (4.41) with the initial (wrong) model forever;
* ``"slotine-li"``: the classical adaptive law (armlab.controllers.chain_adaptive);
* ``"exact"``: (4.41) with the true base parameters (the reference for tracking).

:func:`run_arm_case` returns the summary (the two-link keys of armlab.diagrams.balsi
plus ``base_parameters``, ``torque_prediction_rms_Nm``, ``torque_rms_Nm`` and the
tracking error over the last 2 s); :func:`compare_arm` runs all four.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator, SimulatorConfig
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput

from armlab.controllers.balsi_chain import ChainBalsiIdentifier, determined
from armlab.controllers.chain_adaptive import (
    CertaintyEquivalenceController,
    SlotineLiChainController,
)
from armlab.controllers.feedback_linearization import DesiredTrajectorySource
from armlab.diagrams.balsi_arm_cases import ArmBalsiCase, parameter_box, rank_rtol
from armlab.diagrams.balsi_prior import prior_covariance
from armlab.diagrams.balsi_run import (
    SETTLE_TOL,
    SWITCH_RTOL,
    count_switches,
    settle_time,
    tracking_summary,
)
from armlab.diagrams.balsi_scale import arm_scale
from armlab.diagrams.built import BuiltDiagram
from armlab.diagrams.simulate import Watch, run_simulation
from armlab.diagrams.torque_prediction import (
    HELD_OUT_SAMPLES,
    TorqueTruth,
    held_out_states,
    path_grid,
    prediction_metrics,
)
from armlab.errors import ArmlabInputError
from armlab.models.arm import load_arm
from armlab.models.base_regressor import BaseRegressor, baxter_base_regressor
from armlab.models.options import ModelOptions
from armlab.models.payload import add_payload_body, payload_parameters
from armlab.models.plant import add_arm, add_s1_springs

IDENTIFIERS = ("balsi", "none", "slotine-li", "exact")
ARM = "right"
RATE_BOUND = 20.0          # rad/s, as the delay experiment
TORQUE_BOUND = 1e3         # N m, 20x Baxter's largest effort limit
ERROR_BOUND = 1.0          # rad
LAST_WINDOW_S = 2.0
_MODELS: dict = {}


def arm_model(options: ModelOptions | None = None) -> tuple[BaseRegressor, object]:
    """The (cached) base-parameter model of the right arm and its ArmDynamics."""
    options = options or ModelOptions()
    key = repr(options.describe())
    if key not in _MODELS:
        _MODELS[key] = baxter_base_regressor(ARM, options)
    return _MODELS[key]


def payload_frame(dyn) -> str:
    """The frame the payload hangs from: the chain's end effector (Baxter's gripper)."""
    return dyn.chain.end_effectors[0]


def true_and_initial(case: ArmBalsiCase, model: BaseRegressor,
                     frame: str = "right_gripper") -> tuple[np.ndarray, np.ndarray]:
    """``(beta_true, beta_0)``: the plant's base parameters (URDF + payload at
    ``frame``) and the initial model's (link masses scaled by ``1 + model_error``, no
    payload)."""
    pm = model.full.model
    theta = model.full.parameters_of(pm)
    pay = np.zeros_like(theta)
    if case.payload.mass > 0:
        j, pi = payload_parameters(pm, frame, case.payload)
        pay[10 * (j - 1):10 * j] = pi
    wrong = theta.copy()
    wrong[:model.full.n_inertial] *= 1.0 + case.model_error
    return model.of_theta(theta + pay), model.of_theta(wrong)


def check_identifier(identifier: str) -> str:
    if identifier not in IDENTIFIERS:
        raise ArmlabInputError(
            f"unknown identifier {identifier!r}; choose from {', '.join(IDENTIFIERS)}")
    return identifier


def make_arm_balsi_diagram(case: ArmBalsiCase, identifier: str = "balsi",
                           options: ModelOptions | None = None) -> BuiltDiagram:
    """The closed loop of ``case`` with ``identifier`` (module docstring)."""
    check_identifier(identifier)
    options = options or ModelOptions()
    model, dyn = arm_model(options)
    n, frame = dyn.n, payload_frame(dyn)
    case = case.with_(dof=n, scale=arm_scale(model))
    beta_true, beta0 = true_and_initial(case, model, frame)
    lower, upper = parameter_box(model, frame, case.scale)
    path = case.path(dyn)
    q0 = np.array(path.start, float)

    builder = DiagramBuilder()
    plant = builder.AddNamedSystem("plant", MultibodyPlant(0.0))
    chain = load_arm(ARM, options)
    instance = add_arm(plant, ARM, options, chain=chain)
    add_payload_body(plant, frame, case.payload, instance, name="payload")
    plant.Finalize()
    add_s1_springs(builder, plant, chain, options)
    desired = builder.AddNamedSystem("desired", DesiredTrajectorySource(path, 0.0))
    systems = {"plant": plant, "desired": desired}
    hold = model.inverse_dynamics(beta0, q0, np.zeros(n), np.zeros(n))
    if identifier == "slotine-li":
        M0 = dyn.mass_matrix(q0) * (1.0 + case.model_error)
        controller = builder.AddNamedSystem("controller", SlotineLiChainController(
            model, case.period, beta0, lam=case.alpha, kd=case.beta * np.diag(M0),
            gamma=case.sl_gamma, initial_torque=hold))
        theta_port = controller.GetOutputPort("theta_hat")
    else:
        controller = builder.AddNamedSystem("controller", CertaintyEquivalenceController(
            model, case.period, case.alpha, case.beta, initial_torque=hold))
        if identifier == "balsi":
            ident = builder.AddNamedSystem("identifier", ChainBalsiIdentifier(
                model, beta0, lower, upper, case.period, case.T, case.P_V, case.P_a,
                case.a_floor, case.gamma, case.law, rank_rtol(case, model.p),
                quadrature=case.quadrature, metric=case.metric,
                path_samples=path_grid(path),
                prior=prior_covariance(model, lower, upper, frame, case.scale)
                if case.metric == "prior" else None))
            builder.Connect(plant.get_state_output_port(), ident.GetInputPort("state"))
            builder.Connect(controller.GetOutputPort("torque"),
                            ident.GetInputPort("applied_torque"))
            builder.Connect(desired.get_output_port(), ident.GetInputPort("desired"))
            theta_port = ident.GetOutputPort("theta_hat")
            systems["identifier"] = ident
        else:
            fixed = beta_true if identifier == "exact" else beta0
            source = builder.AddNamedSystem("theta_hat_0", ConstantVectorSource(fixed))
            theta_port = source.get_output_port()
        builder.Connect(theta_port, controller.GetInputPort("theta_hat"))
    systems["controller"] = controller
    builder.Connect(plant.get_state_output_port(), controller.GetInputPort("state"))
    builder.Connect(desired.get_output_port(), controller.GetInputPort("desired"))
    builder.Connect(controller.GetOutputPort("torque"), plant.get_actuation_input_port())
    loggers = {}
    for name, port in (("state", plant.get_state_output_port()),
                       ("torque", controller.GetOutputPort("torque")),
                       ("theta_hat", theta_port),
                       ("desired", desired.get_output_port())):
        logger = LogVectorOutput(port, builder, case.period)
        logger.set_name(f"{name}_logger")
        loggers[name] = logger
    builder.ExportOutput(controller.GetOutputPort("torque"), "torque")
    builder.ExportOutput(theta_port, "theta_hat")
    diagram = builder.Build()
    diagram.set_name(f"balsi_arm_{case.name}_{identifier}")

    def set_initial(built, ctx):
        pctx = plant.GetMyMutableContextFromRoot(ctx)
        plant.SetPositions(pctx, q0)
        plant.SetVelocities(pctx, np.zeros(n))

    return BuiltDiagram(diagram, systems, loggers, handles={
        "model": model, "dynamics": dyn, "path": path, "q0": q0, "beta_true": beta_true,
        "case": case, "payload_frame": frame,
        "beta0": beta0, "lower": lower, "upper": upper, "identifier": identifier},
        config={"case": case.describe(), "identifier": identifier,
                "base_parameters": model.p}, set_initial=set_initial)


@dataclass
class ArmBalsiRun:
    summary: dict
    t: np.ndarray
    state: np.ndarray
    desired: np.ndarray
    torque: np.ndarray
    theta_hat: np.ndarray
    events: tuple


def make_simulator(built: BuiltDiagram, case: ArmBalsiCase) -> Simulator:
    simulator = Simulator(built.diagram, built.initial_context())
    ApplySimulatorConfig(SimulatorConfig(integration_scheme=case.integrator,
                                         accuracy=case.accuracy, max_step_size=case.period,
                                         use_error_control=True,
                                         publish_every_time_step=False), simulator)
    return simulator


def _watches(built: BuiltDiagram):
    plant, path = built.plant, built.handles["path"]
    torque = built.diagram.GetOutputPort("torque")
    port = plant.get_state_output_port()

    def state(root):
        return port.Eval(plant.GetMyContextFromRoot(root))

    n = built.handles["dynamics"].n
    return [Watch("joint rate (rad/s)", lambda r: state(r)[n:], RATE_BOUND),
            Watch("torque (N m)", lambda r: torque.Eval(r), TORQUE_BOUND),
            Watch("tracking error (rad)", lambda r: state(r)[:n] - path.q(r.get_time()),
                  ERROR_BOUND)]


def run_arm_case(case: ArmBalsiCase, identifier: str = "balsi",
                 options: ModelOptions | None = None) -> ArmBalsiRun:
    """Simulate ``case`` with ``identifier``; summary plus logs."""
    start = time.perf_counter()
    built = make_arm_balsi_diagram(case, identifier, options)
    simulator = make_simulator(built, case)
    build_s = time.perf_counter() - start
    path = built.handles["path"]
    outcome, simulator = run_simulation(built.diagram, case.run_duration(path),
                                        _watches(built), simulator=simulator)
    root = simulator.get_context()
    logs = {k: built.log(k, root) for k in built.loggers}
    t = logs["state"].sample_times()
    state, desired = logs["state"].data().T, logs["desired"].data().T
    torque, theta_hat = logs["torque"].data().T, logs["theta_hat"].data().T
    events = ()
    if "identifier" in built.systems:
        ident = built["identifier"]
        events = ident.events(ident.GetMyContextFromRoot(root))
    theta_final = np.asarray(built.diagram.GetOutputPort("theta_hat").Eval(root), float)
    summary = summarize(case, built, identifier, outcome, t, state, desired, torque,
                        theta_final, events)
    summary["build_s"] = build_s
    return ArmBalsiRun(summary, t, state, desired, torque, theta_hat, events)


def summarize(case, built, identifier, outcome, t, state, desired, torque, theta_final,
              events) -> dict:
    model = built.handles["model"]
    beta_true, beta0 = built.handles["beta_true"], built.handles["beta0"]
    n = built.handles["dynamics"].n
    E = state - desired[:, :2 * n]
    err = np.linalg.norm(E, axis=1)
    e1 = np.abs(E[:, :n]).max(axis=1) if E.size else np.zeros(0)
    marks = [s for s in (1.0, 2.0, 4.0, 6.0, 8.0) if t.size and s <= t[-1] + 1e-9]
    truth = TorqueTruth(built.plant, model)
    path_states, random_states = held_out_states(built.handles["path"], model, case.seed)
    after = [np.asarray(ev.theta_after) for ev in events]
    pred = prediction_metrics(model, truth, path_states, theta_final, beta0, after)
    rand = prediction_metrics(model, truth, random_states, theta_final, beta0)
    last = t[-1] if t.size else 0.0
    window = t >= last - LAST_WINDOW_S
    track = tracking_summary(t, E[:, :n], outcome, "torque (N m)")
    track.pop("_score")
    return track | {
        "case": case.name, "identifier": identifier,
        "arm": built.handles["dynamics"].chain.preset or built.handles["dynamics"].chain.label,
        "status": track["status"], "t_end_s": float(outcome.t_end),
        "divergence_reason": outcome.reason, "wall_s": float(outcome.wall_s),
        "realtime_factor": float(outcome.t_end / outcome.wall_s) if outcome.wall_s > 0 else None,
        "p": model.p, "base_parameters": model.p,
        "theta_true": beta_true.tolist(), "theta_hat_0": beta0.tolist(),
        "theta_hat_final": theta_final.tolist(),
        "theta_error_final": float(np.max(np.abs(theta_final - beta_true))),
        "trigger_times_s": [ev.time for ev in events],
        "trigger_reasons": [ev.reason for ev in events],
        "update_laws": [ev.law for ev in events],
        "update_ms": [ev.update_ms for ev in events],
        "update_ranks": [ev.rank for ev in events],
        "switches": count_switches(events, SWITCH_RTOL) if identifier == "balsi" else None,
        "switch_rtol": SWITCH_RTOL,
        "final_error_norm": float(err[-1]) if err.size else None,
        "final_position_error_norm": float(np.linalg.norm(E[-1, :n])) if err.size else None,
        "final_rate_error_norm": float(np.linalg.norm(E[-1, n:])) if err.size else None,
        "error_norm_at_s": {f"{s:g}": float(np.interp(s, t, err)) for s in marks},
        "max_error_norm": float(err.max()) if err.size else None,
        "max_abs_angle_error_rad": float(e1.max()) if e1.size else None,
        "tracking_error_last_2s_rad": float(e1[window].max()) if e1.size else None,
        "tracking_error_rms_last_2s_rad": float(np.sqrt(np.mean(E[window, :n] ** 2)))
        if e1.size else None,
        "settle_time_s": settle_time(t, err, SETTLE_TOL) if outcome.status == "ok" else None,
        "settle_tol": SETTLE_TOL,
        "torque_peak_nm": np.max(np.abs(torque), axis=0).tolist() if torque.size else None,
        "seed_first_trigger_s": None,
        "samples": int(t.size),
        **pred,
        "torque_prediction_rms_random_Nm": rand["torque_prediction_rms_Nm"],
        "torque_prediction_rel_random": rand["torque_prediction_rel"],
        "torque_rms_random_Nm": rand["torque_rms_Nm"],
        "update_statuses": [ev.status for ev in events],
        "determined_parameters": [determined(ev) for ev in events],
        **completeness(events, pred["torque_prediction_rel_after_event"]),
        "held_out": f"{HELD_OUT_SAMPLES} desired-path states at random times (seed "
                    f"{case.seed}); *_random: {HELD_OUT_SAMPLES} random states of the joint box",
        "payload": case.payload.describe(), "model_error": case.model_error,
    }


def completeness(events, rel_after) -> dict:
    """The identifier's own bound per event (None: no bound, or one not below the
    predicted torque), its completeness flags, and the first complete event with the
    truth-based prediction there (armlab.controllers.balsi_chain)."""
    bounds = [getattr(ev, "predicted_bound_rel", None) for ev in events]
    flags = [bool(getattr(ev, "complete", False)) for ev in events]
    first = flags.index(True) if True in flags else None
    return {"predicted_bound_rel": [b if b is not None and math.isfinite(b) else None
                                    for b in bounds],
            "complete": flags,
            "first_complete_event": None if first is None else first + 1,
            "first_complete_event_s": None if first is None else events[first].time,
            "torque_prediction_rel_after_first_complete":
                None if first is None else rel_after[first]}


def compare_arm(case: ArmBalsiCase, identifiers=IDENTIFIERS) -> dict:
    """Summaries of ``case`` with each identifier, keyed by identifier."""
    return {ident: run_arm_case(case, ident).summary for ident in identifiers}


TABLE_KEYS = ("status", "t_end_s", "trigger_times_s", "switches", "torque_prediction_rel",
              "torque_prediction_rms_Nm", "identified_torque_rms_Nm", "tracking_error_last_2s_rad", "max_abs_angle_error_rad",
              "realtime_factor")


def comparison_table(results: dict) -> str:
    """A Markdown table of :func:`compare_arm`'s results."""
    def fmt(v):
        if isinstance(v, float):
            return f"{v:.3g}"
        if isinstance(v, list):
            return ", ".join(f"{x:.2f}" for x in v) or "-"
        return "-" if v is None else str(v)

    lines = ["| identifier | " + " | ".join(TABLE_KEYS) + " |",
             "|" + " --- |" * (len(TABLE_KEYS) + 1)]
    for ident, s in results.items():
        lines.append(f"| {ident} | " + " | ".join(fmt(s[k]) for k in TABLE_KEYS) + " |")
    return "\n".join(lines)


def events_table(summary: dict) -> str:
    """A Markdown table of one BaLSI run's events: time, reason, law, rank, parameters
    determined, and the torque prediction on the held-out states after the update (N m
    and % of the identified part, armlab.diagrams.torque_prediction)."""
    lines = ["| event | t (s) | reason | law | directions resolved | parameters determined "
             "| prediction rms (N m) | % of the identified torque |",
             "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for k, (t, why, law, rank, det, pred, rel) in enumerate(zip(
            summary["trigger_times_s"], summary["trigger_reasons"], summary["update_laws"],
            summary["update_ranks"], summary["determined_parameters"],
            summary["torque_prediction_rms_after_event_Nm"],
            summary["torque_prediction_rel_after_event"])):
        lines.append(f"| {k + 1} | {t:.2f} | {why} | {law} | {rank} / {summary['p']} | "
                     f"{'-' if det is None else det} | {pred:.3g} | {100 * rel:.3g} |")
    return "\n".join(lines)
