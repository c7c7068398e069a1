"""BaLSI on the 7-DOF Baxter arm (or any serial arm): the closed loop. The payload hangs from the chain's end effector (Baxter: the gripper).

``make_arm_balsi_diagram(case, identifier)`` wires::

    desired path --> controller (100 Hz, ZOH) --torque--> MultibodyPlant (+ payload) <- S1 spring
                        ^ theta_hat                         | state
                        +--- identifier <-- applied torque, state, desired

with ``identifier`` one of

* ``"balsi"``: (4.41) on the base-parameter model + :class:`ChainBalsiIdentifier`;
* ``"none"``: (4.41) with the initial (wrong) model forever;
* ``"slotine-li"``: the classical adaptive law (armlab.controllers.chain_adaptive);
* ``"exact"``: (4.41) with the true base parameters (the reference for tracking).

:func:`armlab.experiments.balsi_arm.run_arm_case` runs it and
:mod:`armlab.scoring.balsi_arm` summarizes the run.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from armlab.controllers.balsi_chain import ChainBalsiIdentifier
from armlab.controllers.chain_adaptive import (
    CertaintyEquivalenceController,
    SlotineLiChainController,
)
from armlab.controllers.feedback_linearization import DesiredTrajectorySource
from armlab.diagrams.balsi_arm_cases import ArmBalsiCase, parameter_box, rank_rtol
from armlab.diagrams.balsi_prior import prior_covariance
from armlab.diagrams.balsi_scale import arm_scale
from armlab.diagrams.built import BuiltDiagram, add_loggers
from armlab.scoring.torque_prediction import path_grid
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


@dataclass(frozen=True)
class ArmBalsiHandles:
    """What a BaLSI run on a serial arm needs besides its systems.

    Attributes:
        model: the base-parameter model (:class:`~armlab.models.base_regressor.BaseRegressor`).
        dynamics: the arm's :class:`~armlab.models.dynamics.ArmDynamics`.
        path: the desired path.
        q0: the start pose, rad.
        beta_true: the plant's true base parameters (with the payload).
        case: the :class:`~armlab.diagrams.balsi_arm_cases.ArmBalsiCase`.
        payload_frame: the frame the payload hangs from.
        beta0: the initial (wrong) estimate.
        lower, upper: the identifier's parameter box.
        identifier: which identifier runs.
    """

    model: object
    dynamics: object
    path: object
    q0: np.ndarray
    beta_true: np.ndarray
    case: object
    payload_frame: str
    beta0: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    identifier: str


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


def _add_plant(builder, options: ModelOptions, frame: str, payload):
    """The arm's MultibodyPlant with the payload body at ``frame`` (unknown to the
    controller), finalized, and its S1 springs."""
    plant = builder.AddNamedSystem("plant", MultibodyPlant(0.0))
    chain = load_arm(ARM, options)
    instance = add_arm(plant, ARM, options, chain=chain)
    add_payload_body(plant, frame, payload, instance, name="payload")
    plant.Finalize()
    add_s1_springs(builder, plant, chain, options)
    return plant


def _add_identifier(builder, case: ArmBalsiCase, model: BaseRegressor, beta0, box,
                    frame: str, path, wired):
    """The BaLSI identifier of the chain over the box ``(lower, upper)``, fed the
    plant's state, the controller's torque and the desired state (``wired``: plant,
    controller, desired)."""
    lower, upper = box
    plant, controller, desired = wired
    ident = builder.AddNamedSystem("identifier", ChainBalsiIdentifier(
        model, beta0, lower, upper, case.period, case.T, case.P_V, case.P_a,
        case.a_floor, case.gamma, case.law, rank_rtol(case, model.p),
        quadrature=case.quadrature, metric=case.metric,
        path_samples=path_grid(path),
        prior=prior_covariance(model, lower, upper, frame, case.scale)
        if case.metric == "prior" else None))
    builder.Connect(plant.get_state_output_port(), ident.GetInputPort("state"))
    builder.Connect(controller.GetOutputPort("torque"), ident.GetInputPort("applied_torque"))
    builder.Connect(desired.get_output_port(), ident.GetInputPort("desired"))
    return ident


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
    plant = _add_plant(builder, options, frame, case.payload)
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
            ident = _add_identifier(builder, case, model, beta0, (lower, upper), frame,
                                    path, (plant, controller, desired))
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
    loggers = add_loggers(builder, (("state", plant.get_state_output_port()),
                       ("torque", controller.GetOutputPort("torque")),
                       ("theta_hat", theta_port),
                       ("desired", desired.get_output_port())), case.period)
    builder.ExportOutput(controller.GetOutputPort("torque"), "torque")
    builder.ExportOutput(theta_port, "theta_hat")
    diagram = builder.Build()
    diagram.set_name(f"balsi_arm_{case.name}_{identifier}")

    def set_initial(built, ctx):
        pctx = plant.GetMyMutableContextFromRoot(ctx)
        plant.SetPositions(pctx, q0)
        plant.SetVelocities(pctx, np.zeros(n))

    return BuiltDiagram(diagram, systems, loggers, handles=ArmBalsiHandles(
        model=model, dynamics=dyn, path=path, q0=q0, beta_true=beta_true, case=case,
        payload_frame=frame, beta0=beta0, lower=lower, upper=upper, identifier=identifier),
        config={"case": case.describe(), "identifier": identifier,
                "base_parameters": model.p}, set_initial=set_initial)
