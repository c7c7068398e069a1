"""The extremum-seeking loop of Fig. 2.7 as a diagram:
:class:`~armlab.optimization.extremum_seeking.ExtremumSeeker` <-> a cost block
(:class:`~armlab.optimization.extremum_seeking.StaticMap`, or any system with a ``B``
input and a ``cost`` output), one iteration per time unit. Its runner is
:func:`armlab.simulation.extremum_seeking.run_es`.
"""

from __future__ import annotations

from dataclasses import dataclass

from pydrake.systems.framework import DiagramBuilder, System

from armlab.diagrams.built import BuiltDiagram, add_loggers
from armlab.optimization.es_design import ESDesign
from armlab.optimization.extremum_seeking import ExtremumSeeker, StaticMap


@dataclass(frozen=True)
class ESHandles:
    """What an ES run needs besides its systems: its design
    (:class:`~armlab.optimization.es_design.ESDesign`)."""

    design: object

def make_es_diagram(design: ESDesign, fn) -> BuiltDiagram:
    """Fig. 2.7 as a Diagram: ExtremumSeeker <-> StaticMap(fn), with named loggers.

    ``fn`` may also be a cost system itself (input 0: B, output 0: cost, and an
    ``evaluations`` count), e.g. the executed-motion block
    :class:`armlab.diagrams.executed_cost.ExecutedEnergyBlock`.

    Returns:
        A :class:`~armlab.diagrams.built.BuiltDiagram` with systems ``es`` and
        ``cost``, loggers ``B``, ``B_hat``, ``cost``, ``running_mean`` (one sample per
        iteration) and the exported output ``B_hat``.
    """
    builder = DiagramBuilder()
    es = builder.AddNamedSystem("es", ExtremumSeeker(design))
    cost = builder.AddNamedSystem("cost", fn if isinstance(fn, System) else
                                  StaticMap(fn, design.n))
    builder.Connect(es.GetOutputPort("B"), cost.get_input_port(0))
    builder.Connect(cost.get_output_port(0), es.get_input_port(0))
    if cost.HasInputPort("iteration"):  # a block that keys its noise on l
        builder.Connect(es.GetOutputPort("iteration"), cost.GetInputPort("iteration"))
    logs = add_loggers(builder, (("B", es.GetOutputPort("B")), ("B_hat", es.GetOutputPort("B_hat")),
                       ("cost", cost.get_output_port(0)),
                       ("running_mean", es.GetOutputPort("running_mean"))), 1.0)
    builder.ExportOutput(es.GetOutputPort("B_hat"), "B_hat")
    diagram = builder.Build()
    diagram.set_name("extremum_seeking")
    return BuiltDiagram(diagram, {"es": es, "cost": cost}, logs, ESHandles(design))
