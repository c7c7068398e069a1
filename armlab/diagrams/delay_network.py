"""The network stage of the delayed loop: the robot's playout buffer on the command
path and the remote's on the measurement path, both played from tables drawn before
the run (:mod:`armlab.controllers.network_schedule`), in place of the fixed delay
lines when the timing part has a network."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from armlab.controllers.feedback_linearization import desired_vector
from armlab.controllers.network_line import ScheduledLine
from armlab.controllers.network_schedule import (
    ClockSync,
    clock_sync,
    command_schedule,
    measurement_schedule,
    path_plan,
)
from armlab.diagrams.delay_parts import Timing


@dataclass
class NetworkTables:
    """The clock synchronization, the record of what the network did, and the plans
    along the path of the command path's lines (by line: ``"command"``, ``"state"``,
    ``"reference"``; :func:`plan_along_path`)."""

    sync: ClockSync
    stats: dict
    command: object = None  # the command path's Schedule, once built
    plans: dict = field(default_factory=dict)


def plan_along_path(timing: Timing, tables: NetworkTables | None, line: str, f,
                    ahead: float) -> None:
    """Give the command path's ``line`` its plan along the path: ``f(t)`` (the sender's
    feed-forward, a function of time alone) at t_k + ``ahead`` for every slot k
    (:func:`~armlab.controllers.network_schedule.path_plan`); nothing without a
    network, with one slot a packet or with held plans."""
    if tables is None or timing.network.plan == 1 or timing.network.plan_along != "path":
        return
    tables.plans[line] = path_plan(f, tables.sync.offset.size, timing.period, ahead)


def plan_commands(timing: Timing, tables: NetworkTables | None, path, law,
                  preview: float, state: bool) -> None:
    """The plans along the path of kappa's commands and (``state``: the predicted state
    travels with them) of the predicted state: kappa ``law`` on the desired path
    ``preview`` ahead with zero tracking error (its feed-forward), and the desired
    [q; qd] there (:func:`plan_along_path`)."""
    def feed_forward(t):
        d = desired_vector(path, t)
        q, v, a = np.split(d, 3)
        return law(q, v, q, v, a)

    plan_along_path(timing, tables, "command", feed_forward, preview)
    if state:
        n = path.start.size
        plan_along_path(timing, tables, "state", lambda t: desired_vector(path, t)[:2 * n],
                        preview)


def _planned(table, tables: NetworkTables, line: str) -> dict:
    plan = tables.plans.get(line)
    return {} if plan is None else {"plan": plan, "slot": table.slot}


def network_tables(timing: Timing) -> NetworkTables | None:
    """The clock synchronization of a timing part with a network (None without)."""
    net = timing.network
    if net is None:
        return None
    theta = float(net.clock_offset)
    sync = clock_sync(net.up, net.down, timing.period, theta, net.sync, net.horizon, net.seed)
    if not net.estimate:
        sync = ClockSync(np.full_like(sync.offset, theta), sync.round_trip, theta,
                         sync.true_round_trip)
    return NetworkTables(sync, {})


def _command_table(timing: Timing, tables: NetworkTables):
    net = timing.network
    table = command_schedule(net.up, timing.period, net.tick, timing.delay, tables.sync,
                             net.plan, net.underrun, net.ramp_s, net.horizon, net.seed,
                             net.sync)
    tables.stats.update(table.stats)
    tables.command = table
    return table


def command_line(timing: Timing, tables: NetworkTables, n: int, u_init) -> ScheduledLine:
    """The robot's playout buffer of kappa's commands
    (:func:`~armlab.controllers.network_schedule.command_schedule`): it records kappa's
    held output at each period and plays the slot its packets name at each robot tick."""
    table = _command_table(timing, tables)
    return ScheduledLine(n, timing.period, timing.network.tick, table.source, table.gain,
                         u_init, table.ring, shift=1, **_planned(table, tables, "command"))


def reference_line(timing: Timing, tables: NetworkTables, x0) -> ScheduledLine:
    """The predicted state over the command path's packets (the torque's table, never
    ramped: a state cannot decay to zero), the rest state before the first arrival;
    after :func:`command_line`."""
    t = tables.command
    return ScheduledLine(x0.size, timing.period, timing.network.tick, t.source,
                         np.ones_like(t.gain), x0, t.ring, shift=0,
                         **_planned(t, tables, "state"))


def measurement_line(timing: Timing, tables: NetworkTables, n: int, x0) -> ScheduledLine:
    """The remote's playout buffer of the measurement packets, read at D_o
    (:func:`~armlab.controllers.network_schedule.measurement_schedule`)."""
    net = timing.network
    table = measurement_schedule(net.down, timing.period, timing.output_delay, tables.sync,
                                 net.horizon, net.seed, net.sync)
    tables.stats.update(table.stats)
    return ScheduledLine(2 * n, timing.period, timing.period, table.source, table.gain, x0,
                         table.ring, shift=0)


def add_network_input(w, timing: Timing, tables: NetworkTables, n: int, u_init) -> None:
    """The command path: kappa's commands in packets, played out at their stamped
    times by the robot (:func:`command_line`)."""
    line = w.add("delay", command_line(timing, tables, n, u_init))
    w.connect(w.commanded, line.get_input_port())
    w.actuator = w.arriving = line.get_output_port()


def add_network_reference(w, timing: Timing, tables: NetworkTables, source, initial):
    """The impedance baseline's path: the desired (q, qd, qdd) sent D^ ahead in packets,
    played out by the robot at their stamped times; a dry buffer holds the last
    reference whatever ``underrun`` says (a position cannot ramp to zero). Returns the
    port the robot's impedance reads."""
    table = _command_table(timing, tables)
    line = w.add("delay", ScheduledLine(initial.size, timing.period, timing.network.tick,
                                        table.source, np.ones_like(table.gain), initial,
                                        table.ring, shift=0,
                                        **_planned(table, tables, "reference")))
    w.connect(source, line.get_input_port())
    return line.get_output_port()


def add_network_output(w, timing: Timing, tables: NetworkTables, n: int, x0) -> None:
    """The measurement path: samples in packets, read by the remote at its playout
    delay D_o (:func:`measurement_line`)."""
    line = w.add("output_delay", measurement_line(timing, tables, n, x0))
    w.connect(w.measured, line.get_input_port())
    w.measured = line.get_output_port()


def network_record(timing: Timing, tables: NetworkTables | None) -> dict | None:
    """What the JSON says about the network: its settings and what it did."""
    if tables is None:
        return None
    from dataclasses import asdict

    net = timing.network
    return {"up": asdict(net.up), "down": asdict(net.down),
            "clock_offset_s": net.clock_offset, "estimate": net.estimate,
            "sync_s": net.sync, "plan": net.plan, "plan_along": net.plan_along,
            "underrun": net.underrun,
            "tick_s": net.tick, "seed": net.seed, "playout_s": timing.delay,
            "output_playout_s": timing.output_delay, **tables.stats}
