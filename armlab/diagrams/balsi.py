"""Diagrams of the Chapter 4 experiments, one builder for all three identifiers.

``make_balsi_diagram(case, identifier)`` wires the two-link plant, the reference, the
controller and (for ``"balsi"``) the identifier:

* ``"balsi"``: backstepping law (4.41) + :class:`BalsiIdentifier` (event-triggered);
* ``"none"``: backstepping law (4.41) with ``theta_hat = theta_hat_0`` forever;
* ``"slotine-li"``: the classical adaptive law (armlab.controllers.slotine_li).

:mod:`armlab.experiments.balsi_run` simulates it through the shared divergence mechanism
and summarizes a run.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator, SimulatorConfig
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from armlab.controllers.backstepping import BacksteppingController
from armlab.controllers.balsi import BalsiIdentifier
from armlab.controllers.references import JointReference, constant, seed_tracking
from armlab.controllers.slotine_li import SlotineLiController
from armlab.diagrams.balsi_cases import BalsiCase
from armlab.diagrams.built import BuiltDiagram, add_loggers
from armlab.simulation.simulate import Watch
from armlab.errors import ArmlabInputError
from armlab.models.two_link import add_two_link, lumped_parameters

IDENTIFIERS = ("balsi", "none", "slotine-li")
#: Divergence bounds: far beyond anything a 1 m, 3 kg arm does under control.
RATE_BOUND = 50.0          # rad/s
TORQUE_BOUND = 1e4         # N m


def check_identifier(identifier: str) -> str:
    if identifier not in IDENTIFIERS:
        raise ArmlabInputError(
            f"unknown identifier {identifier!r}; choose from {', '.join(IDENTIFIERS)}")
    return identifier


def make_balsi_diagram(case: BalsiCase, identifier: str = "balsi") -> BuiltDiagram:
    """The closed loop of ``case`` with ``identifier`` (see the module docstring).

    Returns:
        A :class:`~armlab.diagrams.built.BuiltDiagram`: systems ``plant``,
        ``reference``, ``controller`` and ``identifier`` (BaLSI) or ``theta_hat_0``
        (no identifier); loggers ``state``, ``torque``, ``theta_hat``, ``desired``;
        exported outputs ``torque``, ``theta_hat``; handles ``theta_true``, ``gravity``
        (the lumped parameters of (4.44)) and ``case``.
    """
    check_identifier(identifier)
    builder = DiagramBuilder()
    plant = builder.AddNamedSystem("plant", MultibodyPlant(0.0))
    add_two_link(plant)
    plant.Finalize()
    lumped = lumped_parameters(plant)
    b = lumped.gravity
    traj = constant(case.q_target) if case.name == "regulation" else seed_tracking
    reference = builder.AddNamedSystem("reference", JointReference(traj))
    ident = source = None
    if identifier == "slotine-li":
        controller = builder.AddNamedSystem("controller", SlotineLiController(
            b, case.theta0, lam=case.sl_lambda, kd=case.sl_kd, gamma=case.sl_gamma))
        theta_port = controller.GetOutputPort("theta_hat")
    else:
        controller = builder.AddNamedSystem(
            "controller", BacksteppingController(b, case.alpha, case.beta))
        if identifier == "balsi":
            ident = builder.AddNamedSystem("identifier", BalsiIdentifier(
                b, case.theta0, case.lower, case.upper, case.period, case.P_V, case.P_a,
                gamma=case.gamma, law=case.law, rank_rtol=case.rank_rtol))
            builder.Connect(plant.get_state_output_port(), ident.GetInputPort("state"))
            builder.Connect(controller.GetOutputPort("torque"), ident.GetInputPort("torque"))
            builder.Connect(reference.GetOutputPort("desired"), ident.GetInputPort("desired"))
            theta_port = ident.GetOutputPort("theta_hat")
        else:
            source = builder.AddNamedSystem("theta_hat_0", ConstantVectorSource(
                np.asarray(case.theta0, float)))
            theta_port = source.get_output_port()
        builder.Connect(theta_port, controller.GetInputPort("theta_hat"))
    builder.Connect(plant.get_state_output_port(), controller.GetInputPort("state"))
    builder.Connect(reference.GetOutputPort("desired"), controller.GetInputPort("desired"))
    builder.Connect(controller.GetOutputPort("torque"), plant.get_actuation_input_port())
    loggers = add_loggers(builder, (("state", plant.get_state_output_port()),
                       ("torque", controller.GetOutputPort("torque")),
                       ("theta_hat", theta_port),
                       ("desired", reference.GetOutputPort("desired"))))
    builder.ExportOutput(controller.GetOutputPort("torque"), "torque")
    builder.ExportOutput(theta_port, "theta_hat")
    diagram = builder.Build()
    diagram.set_name(f"balsi_{case.name}_{identifier}")
    systems = {"plant": plant, "reference": reference, "controller": controller}
    if ident is not None:
        systems["identifier"] = ident
    if source is not None:
        systems["theta_hat_0"] = source
    return BuiltDiagram(diagram, systems, loggers,
                        BalsiHandles(theta_true=lumped.theta, gravity=b, case=case),
                        set_initial=_set_initial)


@dataclass(frozen=True)
class BalsiHandles:
    """What a two-link BaLSI run needs besides its systems.

    Attributes:
        theta_true: the plant's true lumped parameters (4.42).
        gravity: the gravity vector's coefficient of the lumped model.
        case: the :class:`~armlab.diagrams.balsi_cases.BalsiCase` it was built from.
    """

    theta_true: np.ndarray
    gravity: object
    case: object


def _set_initial(built: BuiltDiagram, ctx) -> None:
    case, plant = built.handles.case, built.plant
    pctx = plant.GetMyMutableContextFromRoot(ctx)
    plant.SetPositions(pctx, np.asarray(case.q0, float))
    plant.SetVelocities(pctx, np.asarray(case.v0, float))


def make_simulator(built: BuiltDiagram, case: BalsiCase) -> Simulator:
    """Simulator at the case's initial state, error-controlled RK3 at ``case.accuracy``."""
    simulator = Simulator(built.diagram, built.initial_context())
    ApplySimulatorConfig(SimulatorConfig(integration_scheme=case.integrator,
                                         accuracy=case.accuracy, max_step_size=0.1,
                                         use_error_control=True,
                                         publish_every_time_step=False), simulator)
    simulator.get_mutable_context().SetAccuracy(case.accuracy)  # witness isolation reads it
    return simulator


def balsi_watches(built: BuiltDiagram):
    """Divergence watches: joint rate and torque (a non-finite angle or estimate shows
    in the torque; each watch costs a port evaluation per step, the hot loop)."""
    plant, diagram = built.plant, built.diagram
    torque = diagram.GetOutputPort("torque")
    return [
        Watch("joint rate", lambda root: plant.GetVelocities(plant.GetMyContextFromRoot(root)),
              RATE_BOUND),
        Watch("torque", lambda root: torque.Eval(root), TORQUE_BOUND),
    ]
