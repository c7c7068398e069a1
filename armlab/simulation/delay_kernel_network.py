"""The robot's ticks in the compiled delayed loop (:mod:`armlab.simulation.delay_kernel`):
robot-side sensing and the packet network, played per control period by the
diagram's own objects.

* The network (:mod:`armlab.diagrams.delay_network`): its tables are drawn before the
  run from seeds and indices only (:mod:`armlab.controllers.network_schedule`); the
  robot's playout buffers of the torque and of the predicted state, and the remote's of
  the measurement, are the diagram's
  :class:`~armlab.controllers.network_line.ScheduledLine` objects, stepped here tick by
  tick through their own :meth:`~armlab.controllers.network_line.ScheduledLine.advance`
  (what their discrete update does). The torque's and reference's outputs of a period's
  ticks depend on what the remote sent before it only, so they are played before the
  compiled period runs.
* The encoders (:class:`~armlab.controllers.robot_encoder.RobotEncoder`, the block the
  diagram adds): their noise per tick is drawn by the block's own
  :func:`~armlab.controllers.robot_encoder.reading_noise` and handed to the compiled
  period, which reads and filters by the block's compiled update
  (:mod:`armlab.models.kernels.encoder`) at each tick
  (:func:`armlab.models.kernels.delay_ticks.advance_ticks`).

A period of Ts is m ticks of Ts / m, m the least common multiple of the network's
ticks a period (Ts / tick) and the encoders' (Ts f_r); each must be whole.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from armlab.controllers.robot_encoder import noise_table
from armlab.diagrams.delay_network import (
    command_line,
    measurement_line,
    network_record,
    network_tables,
    plan_commands,
    reference_line,
)
from armlab.diagrams.delay_stages import robot_encoder


@dataclass
class PeriodTicks:
    """One period's tick tables for the compiled robot side: per tick the held torque
    ``u`` (m, n) and reference ``ref`` (m, 2n), whether the encoders read at its start
    (``reads``, m) and their noise (``noise``, m x n); the encoders' Delta, filter pole
    and T_r; the tick's length ``h``, s."""

    u: np.ndarray
    ref: np.ndarray
    reads: np.ndarray
    noise: np.ndarray
    resolution: float
    lam: float
    enc_tick: float
    h: float


def _whole(x: float) -> int | None:
    k = round(x)
    return int(k) if k >= 1 and abs(x - k) <= 1e-9 * max(1.0, x) else None


def tick_unsupported(cfg) -> str | None:
    """A robot-side rate the period is not a whole number of ticks of (one phrase), or
    None (the network's tick is checked by its timing part)."""
    sensing = cfg.robot.sensing
    if sensing is not None and _whole(cfg.period * sensing.rate) is None:
        return (f"robot-side sensing at {sensing.rate!r} Hz (the period {cfg.period!r} s "
                "is not a whole number of its ticks)")
    return None


def ticks_phrase(cfg) -> str:
    """What of the robot's ticks the compiled loop runs for ``cfg``, for the record's
    ``backend_reason`` ("" where it steps whole periods)."""
    parts = [what for on, what in ((cfg.robot.sensing is not None, "robot-side sensing"),
                                   (cfg.timing.network is not None, "the packet network"))
             if on]
    if not parts:
        return ""
    return f" (at the robot's ticks, {_grid(cfg)[2] / cfg.period:g} Hz: {', '.join(parts)})"


def _grid(cfg) -> tuple[int, int, int]:
    """(the network's ticks a period, the encoders' ticks a period, m: the ticks a
    period the compiled robot side steps, their least common multiple); 1 for a part
    that is off."""
    t = cfg.timing
    a = _whole(cfg.period / t.network.tick) if t.network is not None else 1
    b = _whole(cfg.period * cfg.robot.sensing.rate) if cfg.robot.sensing else 1
    return a, b, a * b // math.gcd(a, b)


def uses_ticks(cfg) -> bool:
    """Whether the robot side changes within a period (sensing, or a network)."""
    return cfg.robot.sensing is not None or cfg.timing.network is not None


class RobotTicks:
    """The playout buffers and encoders of one run, stepped period by period.

    Args:
        cfg: the loop.
        arm, robot, remote: its resolved arm, robot side and remote side
            (:mod:`armlab.diagrams.delay_stages`).
        law: kappa's law on the remote model (its commands' plan along the path).
        held: (2, n), the compiled robot side's held encoder readings (set to the
            encoders' state at rest).
    """

    def __init__(self, cfg, arm, robot, remote, law, held: np.ndarray):
        t, n = cfg.timing, arm.n
        x0 = np.concatenate([arm.q0, np.zeros(n)])
        self.n, self.x0, self.timing = n, x0, t
        self.tables = network_tables(t)
        self.command = self.reference = self.measurement = None
        if self.tables is not None:  # the diagram's order: command, measurement, reference
            plan_commands(t, self.tables, arm.path, law, float(remote.preview),
                          robot.stiffness is not None)
            self.command = command_line(t, self.tables, n, remote.u_init)
            if t.output_steps > 0:
                self.measurement = measurement_line(t, self.tables, n, x0)
            if robot.stiffness is not None:  # set only where a predictor runs
                self.reference = reference_line(t, self.tables, x0)
        self.states = {line: line.initial_state() for line in
                       (self.command, self.reference, self.measurement) if line is not None}
        a, b, m = _grid(cfg)
        self.m = m
        self.every_u, self.enc_per_period, self.every_enc = m // a, b, m // b
        self.h = cfg.period / m
        self.encoder = None
        self.enc = (0.0, 0.0, 1.0, 0, 0.0)  # (T_r, Delta, noise, seed, lam): unused
        if cfg.robot.sensing is not None:
            self.encoder = robot_encoder(cfg.robot, arm)
            self.enc = self.encoder.constants
            held[:] = self.encoder.initial_state()[:2 * n].reshape(2, n)

    def record(self) -> dict | None:
        """What the JSON says about the network (the diagram's record)."""
        return network_record(self.timing, self.tables)

    def _play(self, line, value, fixed, size: int) -> np.ndarray:
        """(m, size): the line's output at each tick of the period (``fixed`` without
        the line), ``value`` its input at the period's start."""
        if line is None:
            return np.broadcast_to(fixed, (self.m, size))
        out = np.empty((self.m, size))
        x = self.states[line]
        for i in range(0, self.m, self.every_u):
            x = line.advance(x, value if line.records(x) else None)
            out[i:i + self.every_u] = line.output_of(x)
        self.states[line] = x
        return out

    def period(self, k: int, sent, predicted, arriving, reference) -> PeriodTicks:
        """The tables of period k: ``sent`` what kappa held before t_k (the command
        buffer records it), ``predicted`` P(t_k) (the reference buffer's input);
        ``arriving``, ``reference`` the fixed lines' outputs without a network."""
        n, m = self.n, self.m
        u = np.ascontiguousarray(self._play(self.command, sent, arriving, n))
        ref = np.ascontiguousarray(self._play(self.reference, predicted, reference, 2 * n))
        reads = np.zeros(m, dtype=np.bool_)
        noise = np.zeros((m, n))
        if self.encoder is not None:
            reads[::self.every_enc] = True
            _, _, sigma, seed, _ = self.enc
            noise[::self.every_enc] = noise_table(seed, k * self.enc_per_period,
                                                  self.enc_per_period, n, sigma)
        return PeriodTicks(u, ref, reads, noise, self.enc[1], self.enc[4], self.enc[0],
                           self.h)

    def measured(self, y: np.ndarray) -> np.ndarray | None:
        """What the remote reads at t_k through its playout buffer (the buffer's output
        before its update there, which records ``y``), or None without one."""
        line = self.measurement
        if line is None:
            return None
        x = self.states[line]
        out = line.output_of(x).copy()
        self.states[line] = line.advance(x, y if line.records(x) else None)
        return out

