"""Adaptive delay compensation: the predictor's model and kappa's are
the BaLSI estimate, updated at its events.

What the remote side adds to the delayed loop of :mod:`armlab.diagrams.delay`::

    plant --state--> [sensor, output delay] --measured--> identifier <-- desired (lagged D_o)
      actuator --> [TorqueReport] --mean torque--> [output delay] ----^
                                          identifier --theta_hat--> predictor, controller

Pairing. The identifier integrates the momentum identity
(4.11)-(4.13) on the remote side's data: the measured state and, with it, the torque
that *acted* on the arm over the same period. That is not what the controller sent (it
left D earlier and, in the robust design, the robot's own loop adds to it): the robot
reports the mean of its actuator torque over each period
(:class:`armlab.models.plant_effects.TorqueReport`), and the report travels with the
state through the same output delay, so each state increment meets its own torque.
The remote side samples at its control rate only, so the identifier's quadrature is
the trapezoid on Ts; its coordinates are joint-relative (:data:`METRIC`).

Models. The estimate ``beta`` are the base parameters of the arm (links and payload)
(:mod:`armlab.models.base_regressor`); the remote model of an estimate is
:func:`armlab.models.perturb.with_base_parameters` of the URDF arm, behind the local
loop when the design has one (then only its inertia matters: gravity is the robot's).
Each system rebuilds its model when the estimate changes (cached per estimate).

Excitation. The arm is held still until the first computed torque arrives at t = D;
what the identifier sees then (the holding torque against G(q0)) fixes the gravity
combinations at q0, so an early event (the trigger period ``adaptive_period``, default
0.25 s) makes the model explain the held arm before any torque computed from it
arrives; the motion after t = D excites the rest, and the Lyapunov trigger (4.10) fires
when the tracking error grows.

``adaptive``: ``"balsi"`` (the estimate above), ``"exact"`` (the base-parameter model
held at the plant's true values, payload included: the reference), ``"none"`` (the
fixed model of the design, no regressor).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.systems.primitives import DiscreteTimeDelay

from armlab.controllers.balsi_chain import ChainBalsiIdentifier, determined
from armlab.controllers.feedback_linearization import DesiredTrajectorySource
from armlab.diagrams.balsi_arm_cases import ArmBalsiCase, parameter_box
from armlab.scoring.torque_prediction import (
    TorqueTruth,
    held_out_states,
    prediction_metrics,
)
from armlab.errors import ArmlabInputError
from armlab.models.base_regressor import BaseRegressor
from armlab.models.payload import Payload, payload_parameters
from armlab.models.perturb import (
    scale_link_masses,
    with_base_parameters,
    with_inertial_parameters,
)
from armlab.models.plant_effects import TorqueReport
from armlab.models.regressor import arm_regressor, base_parameters

ADAPTIVE = ("none", "balsi", "exact")
#: The trigger's floor (4.10), as the V of this angle error on one joint, rad: the arm is
#: held still until t = D while the path moves on, so without a floor (4.10) would fire
#: at every sample of the hold on the same, motionless, data.
TRIGGER_FLOOR_RAD = 0.05
#: The remote side has the state at its control rate only: the trapezoid on Ts.
QUAD = "trapezoid"
#: The identifier's coordinates: each base parameter weighed by its effect on every
#: joint's torque *relative to that joint's own* (armlab.models.physical.joint_metric).
#: A predictor integrates M^-1 (...): the wrist roll's inertia (3e-4 kg m^2) must be
#: right relative to the wrist, which the plain torque metric ignores next to the
#: shoulder; with it the estimate predicted the torques to 0.06 % and still made W2's
#: inertia 20x too large, and the robust design diverged.
METRIC = "joint"
#: The identifier's rank test there: the trapezoid's error of Z - G beta is ~1e-3 of
#: |Z|, and the loop's figures were measured with this threshold (the 7-DOF loop's
#: numerical-rank default with the gate alone was not tried here).
RANK_RTOL = 1e-9
_MODELS: dict = {}


@dataclass
class Adaptation:
    """What the remote side adapts (module docstring).

    Attributes:
        model: the BaseRegressor of the arm as the remote side sees it.
        beta_true: its true base parameters (the plant's; behind a local loop, the
            robot's own model, which its loop and observer make the arm behave as).
        beta0: the initial estimate (the remote model's link masses, no payload).
        exact: the remote model of ``beta_true`` (the reference runs).
        remote_of: ``beta -> remote model``.
        looped: the identifier reads the command as it arrives at the robot (behind a
            local loop) instead of the actuator torque.
    """

    model: object
    beta_true: np.ndarray
    beta0: np.ndarray
    exact: object
    remote_of: object
    looped: bool


def presented_regressor(presented):
    """The (cached) BaseRegressor of an arm model ``presented`` (an ArmDynamics: the
    URDF arm, or the gravity-free damped arm behind a local loop); its known torque is
    the model's spring and damping."""
    b = np.asarray(presented.damping, float) if presented.options.damping else None
    key = (presented.arm, repr(presented.options.describe()),
           None if b is None else b.tobytes())
    if key not in _MODELS:
        reg, dyn = arm_regressor(presented.arm, presented.options)

        def known(q, v, dyn=dyn, b=b):
            out = dyn.spring_term(q)
            return out if b is None else out + b * v

        _MODELS[key] = BaseRegressor(reg, base_parameters(reg), known)
    return _MODELS[key]


def adaptation(model_error: float, payload_kg: float, chain, nominal, rmodel, to_remote,
               looped: bool) -> Adaptation:
    """The :class:`Adaptation` of a configuration: the remote model's link-mass error,
    the plant's payload, ``nominal`` the URDF arm, ``rmodel`` the robot's model,
    ``to_remote`` the design's transform of an arm into the model the remote side uses
    (behind the local loop, or itself)."""
    wrong = scale_link_masses(nominal, 1.0 + model_error)
    model = presented_regressor(to_remote(wrong))
    beta0 = model.of_model(to_remote(wrong).model)
    if looped:
        exact = to_remote(rmodel)
        beta_true = model.of_model(exact.model)
    else:
        theta = model.full.parameters_of(nominal.model)
        if payload_kg > 0:
            j, pi = payload_parameters(model.full.model, chain.end_effectors[0],
                                       Payload(float(payload_kg)))
            theta[10 * (j - 1):10 * j] += pi
        exact = to_remote(with_inertial_parameters(nominal, theta))
        beta_true = model.of_theta(theta)

    last = {"model": to_remote(wrong)}

    def remote_of(beta):
        # the projection is a conic solve; should it fail on an estimate, the remote
        # side keeps the last model it had (the identifier's next event tries again)
        try:
            last["model"] = to_remote(with_base_parameters(nominal, model, beta))
        except ArmlabInputError:
            pass
        return last["model"]

    return Adaptation(model, beta_true, beta0, exact, remote_of, looped)


def add_identifier(builder, cfg, chain, ad: Adaptation, torque, measured, path, systems):
    """The identifier and the robot's torque report (of ``torque``: the actuator torque,
    or behind a local loop the command as it arrives), wired as the module docstring
    says; returns the identifier."""
    model, beta0 = ad.model, ad.beta0
    T, n = cfg.period, chain.n
    N_o = cfg.timing.output_steps
    report = builder.AddNamedSystem("torque_report", TorqueReport(n, T))
    builder.Connect(torque, report.get_input_port())
    reported = report.get_output_port()
    desired = builder.AddNamedSystem("identifier_desired", DesiredTrajectorySource(path, 0.0))
    lagged = desired.get_output_port()
    if N_o > 0:
        # the same timing as the measurement's line (diagrams.delay)
        tline = builder.AddNamedSystem("torque_report_delay",
                                       DiscreteTimeDelay(T, N_o - 1, n))
        builder.Connect(reported, tline.get_input_port())
        reported = tline.get_output_port()
        dline = builder.AddNamedSystem("identifier_desired_delay",
                                       DiscreteTimeDelay(T, N_o - 1, 3 * n))
        builder.Connect(lagged, dline.get_input_port())
        lagged = dline.get_output_port()
        systems.update(torque_report_delay=tline, identifier_desired_delay=dline)
    case = ArmBalsiCase(alpha=float(np.mean(cfg.remote.alpha)),
                        beta=float(np.mean(cfg.remote.beta)),
                        floor_rad=TRIGGER_FLOOR_RAD, dof=n)
    lower, upper = parameter_box(model, chain.end_effectors[0])
    ident = builder.AddNamedSystem("identifier", ChainBalsiIdentifier(
        model, np.clip(beta0, lower, upper), lower, upper, T, cfg.adaptive.period,
        case.P_V, case.P_a, case.a_floor, case.gamma, case.law, RANK_RTOL,
        quadrature=QUAD, metric=METRIC))
    builder.Connect(measured, ident.GetInputPort("state"))
    builder.Connect(reported, ident.GetInputPort("applied_torque"))
    builder.Connect(lagged, ident.GetInputPort("desired"))
    systems.update(torque_report=report, identifier=ident, identifier_desired=desired)
    return ident


def adaptive_metrics(built, run, seed: int = 0) -> dict:
    """``base_parameters``, the events, and the torque prediction of the final, initial
    and after-event estimates on held-out desired-path states
    (:mod:`armlab.scoring.torque_prediction`; headline ``torque_prediction_rel``,
    relative to the part of the torque the identifier estimates).

    The reference is the plant's own torque, Drake's inverse dynamics of the
    MultibodyPlant with its payload body. Without a local loop that is the whole
    torque (links, payload, gravity, spring). Behind a local loop the remote side
    identifies the arm the loop presents, gravity cancelled by the loop and observer
    (:func:`presented_regressor`, known torque the loop's ``b qd``); what its model
    must predict is the torque that moves the plant's inertia, payload included,
    ``M_p(q) qdd + C_p(q, qd) qd`` (Drake, gravity off) ``+ b qd``: the observer absorbs
    the payload's weight, not its inertia. The same error against the robot's own
    model as the loop presents it (no payload: what the arm would behave as were the
    observer perfect) is reported with the suffix ``_presented``.
    """
    ad = built.handles.adaptation
    model, beta_true, beta0 = ad.model, ad.beta_true, ad.beta0
    states, _ = held_out_states(built.handles.path, model, seed)
    if built.config["adaptive"] == "exact":
        final, after = beta_true, []
    else:
        final = beta0 if run.theta_final is None else run.theta_final
        after = [np.asarray(ev.theta_after) for ev in run.events]
    truth = TorqueTruth(built.plant, model, gravity=not ad.looped)
    out = {
        "base_parameters": model.p,
        "trigger_times_s": [float(ev.time) for ev in run.events],
        "trigger_reasons": [ev.reason for ev in run.events],
        "update_ms": [float(ev.update_ms) for ev in run.events],
        "determined_parameters": [determined(ev) for ev in run.events],
        **prediction_metrics(model, truth, states, final, beta0, after),
    }
    if ad.looped:
        out.update(prediction_metrics(
            model, lambda q, v, a: model.inverse_dynamics(beta_true, q, v, a), states,
            final, beta0, after, suffix="_presented"))
    return out
