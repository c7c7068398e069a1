"""The end of the delayed loop's build: its loggers and exported ports, its typed
handles, and the JSON record of how it was built (keys documented in
``docs/delay.md``)."""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from armlab.diagrams.built import add_loggers
from armlab.diagrams.delay_config import DelayConfig
from armlab.diagrams.delay_stages import Arm, Remote, Robot, Wires
from armlab.paths.pick_place import start_hold_of


@dataclass(frozen=True)
class DelayHandles:
    """What a delayed-loop run needs besides its systems.

    Attributes:
        path: the desired path.
        q0: the start pose, rad.
        holding_torque: the actuator torque that holds the plant at rest at q0, N m.
        initial_input: what the input line holds before t = 0.
        model: the remote model (the robot's, for the impedance baseline).
        robot_model: the robot side's model.
        chain: the arm's chain.
        gains: kappa's gains (None for the impedance baseline).
        local_damping_Nms: the robot side's damping per joint, N m s/rad.
        measurement_initial: the rest measurement the output line starts full of.
        adaptation: the BaLSI set-up (:class:`~armlab.diagrams.delay_adaptive.Adaptation`)
            or None.
    """

    path: object
    q0: np.ndarray
    holding_torque: np.ndarray
    initial_input: np.ndarray
    model: object
    robot_model: object
    chain: object
    gains: object
    local_damping_Nms: np.ndarray
    measurement_initial: np.ndarray
    adaptation: object


def delay_handles(arm: Arm, hold, robot: Robot, remote: Remote, x0) -> DelayHandles:
    kappa = remote.model is not None  # kappa's remote model (the baseline has none)
    return DelayHandles(arm.path, arm.q0, hold, remote.u_init,
                        remote.model if kappa else robot.model, robot.model, arm.chain,
                        remote.gains, robot.b_loc, x0, remote.adaptation)


def finish(w: Wires, cfg: DelayConfig, remote: Remote):
    """Loggers every Ts, the exported ports, and the built diagram."""
    builder, T = w.builder, cfg.period
    ports = [("state", w.state), ("commanded_torque", w.commanded),
             ("applied_torque", w.actuator)]
    predictor = remote.predictor
    if remote.controller is not None:
        ports.append(("prediction", w.acted_on))
    if predictor is not None and cfg.remote.correction.kind != "seed":
        ports.append(("disturbance_estimate", predictor.GetOutputPort("disturbance_estimate")))
    if "identifier" in w.systems:
        ports.append(("theta_hat", w.systems["identifier"].GetOutputPort("theta_hat")))
    w.loggers.update(add_loggers(builder, ports, T))
    builder.ExportOutput(w.state, "state")
    builder.ExportOutput(w.commanded, "commanded_torque")
    builder.ExportOutput(w.actuator, "applied_torque")
    if predictor is not None:
        builder.ExportOutput(predictor.GetOutputPort("predicted_state"), "predicted_state")
    diagram = builder.Build()
    diagram.set_name("delay_experiment")
    return diagram


def build_record(cfg: DelayConfig, arm: Arm, hold, robot: Robot, remote: Remote) -> dict:
    """How the loop was built, JSON-ready (``built.config``)."""
    # kappa's loop whatever runs it (the compiled loop builds no controller block)
    t, kappa, ad = cfg.timing, cfg.remote.kind != "impedance", remote.adaptation
    predictor = remote.predictor
    if not kappa:
        scheme = "none"
    else:
        scheme = cfg.remote.rollout.scheme if cfg.remote.correction.kind == "seed" else "rollout"
    return {
        "delay_s": float(t.delay), "delay_steps": t.steps, "period_s": float(t.period),
        "start_hold_s": start_hold_of(arm.path),
        "assumed_delay_s": float(t.assumed), "assumed_delay_steps": t.assumed_steps,
        "output_delay_s": float(t.output_delay), "output_delay_steps": t.output_steps,
        "predictor": scheme,
        "predictor_scheme": None if predictor is None else predictor.describe(),
        "preview_s": float(remote.preview),
        "gains": None if not kappa else remote.gains.describe(),
        "model_error": float(cfg.remote.model_error), "payload_kg": float(cfg.plant.payload_kg),
        "noise_rad": float(cfg.sensor.noise), "seed": int(cfg.sensor.seed),
        "initial_input": cfg.start.input, "plant_time_step_s": float(cfg.plant.time_step),
        "model_options": arm.chain.options_record(cfg.options), "arm": arm.chain.describe(),
        "holding_torque_Nm": hold.tolist(),
        "initial_input_Nm": np.asarray(remote.u_init).tolist(),
        "design": cfg.design, "robot_model_error": float(cfg.robot.model_error),
        "plant": cfg.plant_switches(),
        "switches": cfg.switches(),
        "local_damping_Nms": robot.b_loc.tolist(),
        "local_stiffness_Nm_rad": None if robot.stiffness is None else robot.stiffness.tolist(),
        **({} if robot.rotor_inertia is None else {
            "model_rotor_inertia_kg_m2": robot.rotor_inertia.tolist()}),
        **({} if cfg.robot.sensing is None else {"robot_sensing": {
            **asdict(cfg.robot.sensing),
            "observer_gain_1_s": np.atleast_1d(robot.observer_gain).tolist()}}),
        "adaptive": "none" if ad is None else cfg.adaptive.kind,
        "adaptive_period_s": float(cfg.adaptive.period)
        if cfg.adaptive is not None and cfg.adaptive.kind == "balsi" else None,
        "base_parameters": ad.model.p if ad is not None else None,
    }
