"""The one shape every ``make_*`` diagram builder returns.

A researcher gets the same kind of object from every builder: the built Drake
``Diagram``, its subsystems by name (``plant``, ``controller``, ``predictor``,
``delay``, ``identifier``, ``es``, ``cost``, ...), the loggers by signal name, and
whatever else the experiment needs to start and score a run (the desired path, the
initial configuration, ...). The diagram's useful ports are *exported* under the same
snake_case names, so a script can also use the diagram as a block in a larger one.

Example::

    built = make_delay_diagram(DelayConfig.of(delay=1.0))
    ctx = built.initial_context()
    sim = Simulator(built.diagram, ctx)
    sim.AdvanceTo(6.0)
    log = built.log("state", sim.get_context())
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable

from pydrake.systems.framework import Context, Diagram, System
from pydrake.systems.primitives import LogVectorOutput, VectorLog, VectorLogSink


@dataclass
class BuiltDiagram:
    """A built diagram with named handles.

    Attributes:
        diagram: the built Drake ``Diagram`` (named after the experiment).
        systems: subsystems by the name they carry in the diagram.
        loggers: ``VectorLogSink`` systems by signal name (e.g. ``"state"``).
        handles: the experiment's non-system objects (path, q0, model, ...) as the
            builder's typed handles dataclass (e.g.
            :class:`~armlab.diagrams.delay_record.DelayHandles`).
        config: JSON-ready description of how it was built.
        set_initial: optional ``f(built, root_context)`` that puts the experiment's
            initial conditions into a fresh context (used by :meth:`initial_context`).
    """

    diagram: Diagram
    systems: dict[str, System] = field(default_factory=dict)
    loggers: dict[str, VectorLogSink] = field(default_factory=dict)
    handles: Any = None
    config: dict = field(default_factory=dict)
    set_initial: Callable[["BuiltDiagram", Context], None] | None = None

    def __getitem__(self, name: str) -> System:
        """The subsystem named ``name`` (``built["plant"]``)."""
        try:
            return self.systems[name]
        except KeyError:
            raise KeyError(f"no system {name!r} in {self.diagram.get_name()!r}; it has "
                           f"{', '.join(sorted(self.systems))}") from None

    @property
    def plant(self):
        return self.systems["plant"]

    def initial_context(self) -> Context:
        """A fresh root context with the experiment's initial conditions set."""
        ctx = self.diagram.CreateDefaultContext()
        if self.set_initial is not None:
            self.set_initial(self, ctx)
        return ctx

    def log(self, name: str, root_context: Context) -> VectorLog:
        """The log of signal ``name`` in ``root_context``."""
        return self.loggers[name].FindLog(root_context)

    def port_names(self) -> dict[str, list[str]]:
        """The diagram's exported input and output port names."""
        d = self.diagram
        return {"inputs": [d.get_input_port(i).get_name() for i in range(d.num_input_ports())],
                "outputs": [d.get_output_port(i).get_name()
                            for i in range(d.num_output_ports())]}


def add_loggers(builder, ports, period: float | None = None) -> dict[str, VectorLogSink]:
    """A ``VectorLogSink`` named ``<name>_log`` on each ``(name, port)``, publishing every
    ``period`` s (None: every step), by name: the ``loggers`` of a :class:`BuiltDiagram`."""
    loggers = {}
    for name, port in ports:
        log = (LogVectorOutput(port, builder) if period is None
               else LogVectorOutput(port, builder, period))
        log.set_name(f"{name}_log")
        loggers[name] = log
    return loggers
