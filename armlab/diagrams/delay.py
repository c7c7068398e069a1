"""The input-delay experiment of Chapter 3 as one Drake diagram.

::

    desired (preview D^) ----------------------------------+
                                                           v
    plant.state -> [noise] -> [predictor] --P(t)--> controller kappa, every Ts, ZOH
                                   ^                       | commanded_torque
                                   +------ sent torque ----+
                                                           v
                              DiscreteTimeDelay (Ts, N - 1 updates)  = delay D = N Ts
                                                           | applied_torque
                                                           v
    MultibodyPlant (the arm, + payload) <- S1 spring (applied_generalized_force)

This is (3.7): X -> predictor -> kappa -> DiscreteTimeDelay -> plant, the predictor
fed the torques the controller sends. Without a predictor kappa acts on X.

Timing. The controller updates at t_k = k Ts and holds tau_k on [t_k, t_{k+1}). A
``DiscreteTimeDelay`` updating at the same instants samples the controller's output
*before* the controller's own update (Drake evaluates all discrete updates of one
instant on the same pre-update context), i.e. it receives tau_{k-1} at t_k; with
``delay_time_steps = N - 1`` it hands tau_k to the plant on [t_{k+N}, t_{k+N+1}), a delay
of exactly D = N Ts. D = 0 connects the controller straight to the plant. The
predictor's output P(t_k) is computed from the same pre-update context
(:mod:`armlab.controllers.predictor_system`), so kappa acts on P(t_k) at t_k.

Input history. What the delay line holds for t < D is a choice the seed leaves
implicit; its robot "remains stationary" until t = D, i.e. it was holding itself
before the run. The default, ``initial_input="hold"``, fills the line (and the
predictor's record of sent torques, and the controller's held output) with the
holding torque G(q(0)) of the *plant* at rest at q(0), so the arm stays put until the
first computed torque arrives. ``"zero"`` fills it with zeros: the arm falls under
gravity for D seconds.

Any serial arm: the plant, the controller's model and the predictor come from the
same :class:`~armlab.models.options.ModelOptions`; the desired path defaults to the
pick-and-place path on Baxter's right arm and to a joint-space quintic inside the
limits on any other arm (:func:`armlab.paths.pick_place.default_path`).

Loggers (``state``, ``commanded_torque``, ``applied_torque``, ``prediction``) sample
every Ts; ``prediction`` is the state kappa acted on (P(t_k), or X(t_k) without a
predictor). See :mod:`armlab.simulation.delay` for running and scoring.
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import DiagramBuilder

from armlab.controllers.network_line import ScheduledLine
from armlab.diagrams import delay_stages as stages
from armlab.diagrams.built import BuiltDiagram
from armlab.diagrams.delay_config import DEFAULT_PERIOD, DelayConfig, delay_steps
from armlab.diagrams.delay_plant import (
    PAYLOAD_RADIUS,
    JointMeasurementNoise,
    add_payload,
    add_plant,
    plant_holding_torque,
)
from armlab.diagrams.delay_network import network_record, network_tables, plan_commands
from armlab.diagrams.delay_prediction import add_prediction
from armlab.diagrams.delay_record import build_record, delay_handles, finish
from armlab.errors import ArmlabInputError
from armlab.models.plant_effects import EncoderSensor

__all__ = ["DEFAULT_PERIOD", "DelayConfig", "JointMeasurementNoise", "PAYLOAD_RADIUS",
           "add_payload", "delay_steps", "make_delay_diagram", "plant_holding_torque",
           "resolve_arm"]

#: The arm resolved once for every stage (chain, nominal model, path, start pose).
resolve_arm = stages.resolve_arm


def make_delay_diagram(config: DelayConfig, path=None, *, arm=None) -> BuiltDiagram:
    """Build the delayed closed loop of Chapter 3 (module docstring) from the config's
    parts, one named stage each (:mod:`armlab.diagrams.delay_stages`).

    Args:
        config: the loop's parts (:class:`DelayConfig`).
        path: the desired path (``q``, ``sample``, ``start``, ``duration``; default
            :func:`armlab.paths.pick_place.default_path` for the arm).
        arm: the arm already resolved for ``config`` (:func:`resolve_arm`: chain,
            nominal model, path, start pose), so that a caller that needed it first
            (the run's duration is the path's) does not load the arm again; default:
            resolved here. Give ``path`` or ``arm``, not both.

    Returns:
        A :class:`~armlab.diagrams.built.BuiltDiagram` with systems ``plant``,
        ``controller`` (or ``impedance``), ``desired``, and as configured
        ``predictor``, ``delay``, ``local_loop``, ``local_observer``, ``saturation``,
        ``friction``, ``sensor``, ``output_delay``, ``s1_spring``; loggers ``state``,
        ``commanded_torque``, ``applied_torque``, ``prediction`` (and
        ``disturbance_estimate``); exported outputs ``state``, ``commanded_torque``,
        ``applied_torque`` (and ``predicted_state``); handles
        (:class:`~armlab.diagrams.delay_record.DelayHandles`).
    """
    if not isinstance(config, DelayConfig):
        raise ArmlabInputError(f"make_delay_diagram takes a DelayConfig, got "
                               f"{type(config).__name__}")
    cfg = config
    if arm is None:
        arm = stages.resolve_arm(cfg, path)
    elif path is not None:
        raise ArmlabInputError("make_delay_diagram takes a path or a resolved arm (with "
                               "its path), not both")
    w = stages.Wires(DiagramBuilder())
    plant = add_plant(w.builder, cfg.arm, cfg.options, cfg.plant, arm.chain, w.systems)
    w.state = plant.get_state_output_port()
    hold = plant_holding_torque(plant, arm.q0, arm.chain, cfg.options)
    robot = stages.robot_side(cfg, arm, hold)
    stages.add_robot_sensing(w, cfg.robot, arm)
    tables = network_tables(cfg.timing)
    if cfg.remote.kind == "impedance":
        remote = stages.add_impedance(w, cfg, arm, robot, tables)
    else:
        remote = stages.add_kappa(w, cfg, arm, robot)
        plan_commands(cfg.timing, tables, arm.path, remote.law, cfg.preview,
                      robot.stiffness is not None)
        stages.add_input_line(w, cfg.timing, arm.n, tables, remote.u_init)
        stages.add_local_loop(w, cfg.robot, robot, arm.n, cfg.period)
    stages.add_actuators(w, cfg.plant, arm, plant)
    stages.add_local_observer(w, cfg.robot, robot, arm)
    x0 = stages.add_sensor(w, cfg.sensor, cfg.timing, arm, tables)
    if remote.controller is not None:
        add_prediction(w, cfg, arm, robot, remote, tables)
    diagram = finish(w, cfg, remote)
    handles = delay_handles(arm, hold, robot, remote, x0)
    built = BuiltDiagram(diagram, w.systems, w.loggers, handles, set_initial=_set_initial)
    built.config = build_record(cfg, arm, hold, robot, remote)
    built.config["network"] = network_record(cfg.timing, tables)
    return built


def _set_initial(built: BuiltDiagram, ctx) -> None:
    """The arm at rest at q0, the delay line full of its initial input (what was sent
    before t = 0), the output delay line full of the rest measurement, the robot's
    observer converged at rest, the encoder's last reading error at rest."""
    q0 = built.handles.q0
    plant = built.plant
    pctx = plant.GetMyMutableContextFromRoot(ctx)
    plant.SetPositions(pctx, q0)
    plant.SetVelocities(pctx, np.zeros(q0.size))
    for name, value in (("delay", built.handles.initial_input),
                        ("output_delay", built.handles.measurement_initial),
                        ("reference_delay", built.handles.measurement_initial)):
        line = built.systems.get(name)
        if isinstance(line, ScheduledLine):
            line.GetMyMutableContextFromRoot(ctx).SetDiscreteState(line.initial_state())
        elif line is not None:
            lctx = line.GetMyMutableContextFromRoot(ctx)
            blocks = lctx.get_discrete_state_vector().size() // value.size
            lctx.SetDiscreteState(np.tile(value, blocks))
    enc = built.systems.get("robot_encoder")
    if enc is not None:
        enc.GetMyMutableContextFromRoot(ctx).SetDiscreteState(enc.initial_state())
    obs = built.systems.get("local_observer")
    if obs is not None:
        obs.GetMyMutableContextFromRoot(ctx).SetContinuousState(obs.initial_xi)
    sensor = built.systems.get("sensor")
    if isinstance(sensor, EncoderSensor):
        sensor.GetMyMutableContextFromRoot(ctx).SetDiscreteState(
            sensor.initial_reading_error(q0))
