"""The prediction stage of the delayed loop: the predictor kappa acts on (the seed's
roll-out or integral, or the observer-corrected roll-out), the desired source it
aims at, and the identifier where BaLSI adapts the remote model."""

from __future__ import annotations

import numpy as np
from pydrake.systems.primitives import DiscreteTimeDelay

from armlab.controllers.feedback_linearization import DesiredTrajectorySource
from armlab.controllers.local_loop import fastest_local_rate, substeps_for
from armlab.controllers.observer_predictor import ObserverPredictor
from armlab.controllers.predictor import make_predictor
from armlab.controllers.predictor_system import PredictorSystem
from armlab.diagrams.delay_adaptive import add_identifier
from armlab.diagrams.delay_config import DelayConfig
from armlab.diagrams.delay_network import reference_line
from armlab.diagrams.delay_stages import Arm, Remote, Robot, Wires
from armlab.paths.pick_place import motion_of


def stiff_substeps(cfg: DelayConfig, remote, b_loc, path) -> tuple:
    """(roll-out substeps, observer-prior substeps): the configured ones, raised where
    the local damping makes the arm stiffer than the explicit schemes can step.

    The rate is the fastest mode of M^-1 B along the path on the remote model (the
    remote side knows B and its own model; :func:`fastest_local_rate`). heun2 takes
    Heun steps of two sub-periods, the observer's prior RK4 steps of one period; each
    gets the fewest sub-steps that keep rate x step within half its stability limit
    (:func:`substeps_for`). On Baxter (63 1/s) the configured numbers already do, so
    nothing changes; an arm with a light distal link (several hundred 1/s) gets more.
    Other roll-out methods keep what was asked for.
    """
    ro, corr = cfg.remote.rollout, cfg.remote.correction.kind
    configured = ro.substeps
    if cfg.robot.damping <= 0 or not np.any(b_loc > 0):
        return configured, 1
    # the moving part only: the hold adds no pose, and the samples stay the path's
    rate = fastest_local_rate(remote, b_loc, motion_of(path))
    T = cfg.period
    roll = configured  # None keeps the scheme's own default
    if (ro.method or "heun2") == "heun2" and (corr != "seed" or ro.scheme == "rollout"):
        need = substeps_for(rate, 2.0 * T, "heun")
        roll = need if need > (configured or 1) else configured
    prior = substeps_for(rate, T, "rk4") if corr == "observer" else 1
    return roll, prior


def scheme_of(cfg: DelayConfig, arm: Arm, robot: Robot, remote: Remote):
    """``model -> scheme``: the predictor of the config on a remote model."""
    rm, T = cfg.remote, cfg.period
    horizon = cfg.timing.assumed_steps + cfg.timing.output_steps
    roll_sub, prior_sub = stiff_substeps(cfg, remote.model, robot.b_loc, arm.path)
    c, ro = rm.correction, rm.rollout

    def scheme_on(model):
        if c.kind == "seed":
            return make_predictor(ro.scheme, model, T, horizon, method=ro.method,
                                  substeps=roll_sub, resync=ro.resync, backend=ro.backend)
        return ObserverPredictor(
            model, T, horizon, correction=c.kind, observer_rate=c.observer_rate,
            disturbance_rate=c.disturbance_rate, disturbance_order=c.disturbance_order,
            integral_gain=c.integral_gain,
            initial_disturbance=remote.model.gravity(arm.q0) - remote.record,
            substeps=roll_sub or 1, prior_substeps=prior_sub)
    return scheme_on


def add_reference_line(w: Wires, timing, predictor, tables, x0) -> None:
    """The predicted state P(t_k) sent with the torque computed from it, to the local
    loop's ``reference``: a line of N updates of the predictor's own output (the
    torque line takes N - 1 updates of kappa's held output, one period behind), so
    that P(t_k) reaches the robot on [t_k + D, t_k + D + Ts) with tau_k; over a
    network, the same packets (the command path's table, the output sampled). Before
    the first arrival the line holds the rest state (set at initialisation)."""
    out = predictor.GetOutputPort("predicted_state")
    loop = w.systems["local_loop"]
    if tables is not None and tables.command is not None:
        line = w.add("reference_delay", reference_line(timing, tables, x0))
        w.connect(out, line.get_input_port())
        out = line.get_output_port()
    elif timing.steps > 0:
        line = w.add("reference_delay", DiscreteTimeDelay(timing.period, timing.steps,
                                                          out.size()))
        w.connect(out, line.get_input_port())
        out = line.get_output_port()
    w.connect(out, loop.GetInputPort("reference"))


def add_prediction(w: Wires, cfg: DelayConfig, arm: Arm, robot: Robot, remote: Remote,
                   tables=None) -> None:
    """The predictor between the measurement and kappa (none: kappa on the measured
    state), the desired source, the identifier with its estimate wired to both, and
    the predicted state's line to the robot where the local loop holds the arm on it."""
    ad, controller = remote.adaptation, remote.controller
    balsi = ad is not None and cfg.adaptive.kind == "balsi"
    w.acted_on = w.measured
    if cfg.remote.predicts:
        scheme_on = scheme_of(cfg, arm, robot, remote)
        x0 = np.concatenate([arm.q0, np.zeros(arm.n)])
        predictor = remote.predictor = w.add("predictor", PredictorSystem(
            scheme_on(remote.model), cfg.period, x0, remote.record,
            scheme_of=(lambda beta: scheme_on(ad.remote_of(beta))) if balsi else None,
            parameters=ad.model.p if balsi else 0))
        w.connect(w.measured, predictor.GetInputPort("measured_state"))
        w.connect(w.commanded, predictor.GetInputPort("sent_torque"))
        w.acted_on = predictor.GetOutputPort("predicted_state")
        if cfg.remote.correction.kind != "seed":
            w.connect(predictor.GetOutputPort("disturbance_estimate"),
                      controller.GetInputPort("disturbance"))
        if robot.stiffness is not None:
            add_reference_line(w, cfg.timing, predictor, tables, x0)
    w.connect(w.acted_on, controller.GetInputPort("state"))
    # the horizon runs from the measured instant t_k - D_o to the torque's arrival
    # t_k + D^: kappa aims at the path D^ (not D_o + D^) ahead
    remote.preview = cfg.preview
    desired = w.add("desired", DesiredTrajectorySource(arm.path, remote.preview))
    w.connect(desired.get_output_port(), controller.GetInputPort("desired"))
    if balsi:
        ident = add_identifier(w.builder, cfg, arm.chain, ad,
                               w.arriving if remote.looped else w.actuator, w.measured,
                               arm.path, w.systems)
        theta = ident.GetOutputPort("theta_hat")
        w.connect(theta, controller.GetInputPort("theta_hat"))
        if remote.predictor is not None:
            w.connect(theta, remote.predictor.GetInputPort("theta_hat"))
