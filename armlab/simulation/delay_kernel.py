"""The delayed closed loop (3.7) without a Drake diagram: a per-period driver over the
remote side's own code and a compiled robot side.

Every period Ts, at t_k = k Ts, in the diagram's order (:mod:`armlab.diagrams.delay`):

1. the measurement: the plant state X(t_k) through the sensor (noise
   :class:`~armlab.diagrams.delay_plant.JointMeasurementNoise`, encoder
   :class:`~armlab.models.plant_effects.EncoderSensor`, the same objects) and the
   output delay D_o (over a network, the remote's playout buffer);
2. the predictor's step P(t_k) (the scheme object the diagram's
   :class:`~armlab.controllers.predictor_system.PredictorSystem` steps: the seed's
   roll-out (3.11) or integral (3.8), or the observer-corrected roll-out) on the
   torque held since t_{k-1};
3. kappa (3.72) on P(t_k) against the path D^ ahead,
   :func:`~armlab.controllers.feedback_linearization.kappa_command` (what the
   diagram's controller computes);
4. the input line: tau_k acts on [t_k + D, t_k + D + Ts) (what was sent before t = 0
   fills it: the initial input, then the record of the last torque); over a packet
   network, the robot's playout buffer, tick by tick
   (:mod:`armlab.simulation.delay_kernel_network`);
5. the robot side over the period, compiled
   (:func:`armlab.models.kernels.delay_plant.advance_period`: the plant, friction,
   saturation, local loop, momentum observer; at the robot's ticks where it reads its
   own encoders or a network plays its torque,
   :func:`armlab.models.kernels.delay_ticks.advance_ticks`), and the divergence watches
   of :func:`armlab.simulation.delay.plant_checks` at t_{k+1}.

The logs are sampled as the diagram's loggers sample them (:mod:`armlab.simulation.delay`),
so the same scoring (:func:`~armlab.scoring.delay.metrics`) reads them.
The impedance baseline (the path sent ahead, no torque through the line) has its own
driver on the same compiled robot side (:mod:`armlab.simulation.delay_kernel_impedance`).
What the compiled path does not cover is refused by :func:`unsupported`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from armlab.controllers.feedback_linearization import kappa_command
from armlab.controllers.local_observer import initial_xi
from armlab.diagrams import delay_stages as stages
from armlab.diagrams.delay_config import DelayConfig
from armlab.simulation.delay_kernel_impedance import (
    ImpedanceLoop,
    prepare_impedance,
    run_impedance_loop,
)
from armlab.simulation.delay_kernel_network import RobotTicks, tick_unsupported, uses_ticks
from armlab.simulation.delay_kernel_plant import KernelPlant
from armlab.diagrams.delay_plant import JointMeasurementNoise
from armlab.diagrams.delay_prediction import scheme_of
from armlab.diagrams.delay_record import DelayHandles, build_record, delay_handles
from armlab.simulation.delay import COMMAND_WATCH, DelayRun, plant_checks
from armlab.simulation.simulate import Watch, period_stop, stop_outcome
from armlab.errors import ArmlabInputError
from armlab.models.plant_effects import EncoderSensor


def unsupported(cfg: DelayConfig, duration: float | None = None) -> str | None:
    """What of ``cfg`` the compiled loop does not cover (one phrase), or None."""
    checks = ((cfg.adaptive is not None, f"adaptation ({getattr(cfg.adaptive, 'kind', '')})"),
              (cfg.plant.time_step != 0.0, "a discrete plant (plant time step "
                                           f"{cfg.plant.time_step!r} s)"))
    for bad, what in checks:
        if bad:
            return what
    ticks = tick_unsupported(cfg)
    if ticks is not None:
        return ticks
    if cfg.remote.kind == "impedance" and uses_ticks(cfg):
        # the impedance's driver steps whole periods: no robot ticks yet
        return "the impedance design with robot-side sensing or the packet network"
    if duration is not None:
        k = duration / cfg.period
        if abs(k - round(k)) > 1e-9 * max(1.0, k):
            return f"a duration ({duration!r} s) that is not whole periods"
    return KernelPlant.unsupported_arm(cfg)


@dataclass
class KernelBuilt:
    """What the scoring reads of a loop that ran on the compiled path: its record
    (``config``, as :func:`~armlab.diagrams.delay_record.build_record` writes it), its
    handles, the plant's joint ``limits`` ((lower, upper, effort), from the URDF)."""

    config: dict
    handles: DelayHandles
    limits: tuple


@dataclass
class _Loop:
    """The remote side's objects and the robot side's constants of one run."""

    cfg: DelayConfig
    arm: object
    robot: object
    remote: object
    law: object
    scheme: object
    plant: KernelPlant
    sensor: object
    preview: float
    ticks: RobotTicks | None = None  # the robot's ticks: sensing, the network


def _sensor(cfg: DelayConfig, n: int):
    s = cfg.sensor
    if s.quantize > 0:
        return EncoderSensor(n, cfg.period, s.quantize, s.noise, s.seed)
    if s.noise > 0:
        return JointMeasurementNoise(n, float(s.noise), cfg.period, s.seed)
    return None


def prepare(cfg: DelayConfig, path=None, duration: float | None = None
            ) -> tuple[_Loop, KernelBuilt]:
    """The loop's parts, from the same stages as the diagram's
    (:mod:`armlab.diagrams.delay_stages`), and its record; refused in one line where
    the compiled path does not cover the config (or ``duration``)."""
    why = unsupported(cfg, duration)
    if why is not None:
        raise ArmlabInputError(f"the kernel backend does not cover {why}; use "
                               "--backend diagram (or auto)")
    if cfg.remote.kind == "impedance":  # the path sent ahead, no remote law
        return prepare_impedance(cfg, path, KernelBuilt)
    arm = stages.resolve_arm(cfg, path)
    plant = KernelPlant(cfg, arm)
    robot = stages.robot_side(cfg, arm, plant.holding_torque)
    remote, law, _ = stages.kappa_side(cfg, arm, robot)
    scheme = None
    if cfg.remote.predicts:
        scheme = remote.predictor = scheme_of(cfg, arm, robot, remote)(remote.model)
    remote.preview = cfg.preview
    plant.set_robot(cfg, robot)
    x0 = np.concatenate([arm.q0, np.zeros(arm.n)])
    ticks = RobotTicks(cfg, arm, robot, remote, law, plant.held) if uses_ticks(cfg) \
        else None
    config = build_record(cfg, arm, plant.holding_torque, robot, remote)
    config["network"] = None if ticks is None else ticks.record()
    handles = delay_handles(arm, plant.holding_torque, robot, remote, x0)
    loop = _Loop(cfg, arm, robot, remote, law, scheme, plant, _sensor(cfg, arm.n),
                 float(remote.preview), ticks)
    return loop, KernelBuilt(config, handles, plant.limits)


class _Lines:
    """The delay lines of the loop, as the diagram's DiscreteTimeDelay blocks hold them:
    input (N - 1 updates of kappa's held output), output (N_o - 1 updates of the
    measurement) and the predicted state's (N updates)."""

    def __init__(self, loop: _Loop):
        t = loop.cfg.timing
        self.N, self.No = t.steps, t.output_steps
        self.u_init, self.record = loop.remote.u_init, loop.remote.record
        n = loop.arm.n
        self.x0 = np.concatenate([loop.arm.q0, np.zeros(n)])
        self.tau, self.meas, self.pred = [], [], []

    def measured(self, k: int, y: np.ndarray) -> np.ndarray:
        """What the remote reads at t_k: the measurement of t_k - D_o."""
        self.meas.append(y)
        return self.meas[k - self.No] if k >= self.No else self.x0

    def arriving(self, k: int) -> np.ndarray:
        """The torque the line hands the robot on [t_k, t_k + Ts): tau_{k-N}; the
        record of the last torque sent before t = 0 at k = N - 1, the initial input
        before."""
        j = k - self.N
        if j >= 0:
            return self.tau[j]
        return self.record if j == -1 else self.u_init

    def reference(self, k: int) -> np.ndarray:
        """The predicted state held on [t_k, t_k + Ts): P(t_{k-N}), the rest state
        before the first arrival."""
        return self.pred[k - self.N] if k >= self.N else self.x0


def _measure(loop: _Loop, k: int, x: np.ndarray, prev) -> tuple:
    """(measurement at t_k, the encoder's reading error kept for the next period)."""
    s, n, T = loop.sensor, loop.arm.n, loop.cfg.period
    if s is None:
        return x.copy(), prev
    if isinstance(s, EncoderSensor):
        r = s.reading_error(x[:n], k * T)
        return np.concatenate([x[:n] + r, x[n:] + (r - prev) / T]), r
    nk, nk1 = s.angle_noise(k), s.angle_noise(k - 1)
    return np.concatenate([x[:n] + nk, x[n:] + (nk - nk1) / T]), prev


def _watches(built: KernelBuilt) -> list:
    """The diagram's plant watches (:func:`~armlab.simulation.delay.delay_watches`)
    on (t, x) instead of a context."""
    out = [Watch("plant state", lambda r: r[1])]
    for name, f, bound in plant_checks(built):
        out.append(Watch(name, lambda r, f=f: f(r[0], r[1]), bound))
    return out


def _remote_step(loop: _Loop, s, y, sent, t: float):
    """(P(t_k), d^, tau_k) of the remote side at t_k (steps the scheme state s)."""
    d = None
    if loop.scheme is not None:
        p = np.asarray(loop.scheme.step(s, y, sent), dtype=float)
        if loop.cfg.remote.correction.kind != "seed":
            d = loop.scheme.disturbance_estimate(s)
    else:
        p = y
    smp = loop.arm.path.sample(t + loop.preview)
    tau = kappa_command(loop.law, p, np.concatenate([smp.q, smp.v, smp.a]), d)
    return p, d, np.asarray(tau, dtype=float)


def _remote_reads(loop: _Loop, lines: _Lines, k: int, y: np.ndarray) -> np.ndarray:
    """The measurement the remote reads at t_k: through its playout buffer over a
    network, else the output delay line."""
    if loop.ticks is not None and loop.ticks.measurement is not None:
        return loop.ticks.measured(y)
    return lines.measured(k, y)


def _advance(loop: _Loop, lines: _Lines, k: int, x, xi, sent, p) -> tuple:
    """The robot side over period k (:meth:`KernelPlant.advance`), at the robot's ticks
    where it senses or a network plays its torque (``sent``: what kappa held before
    t_k, which the robot's buffer records then; ``p``: P(t_k))."""
    if loop.ticks is None:
        return loop.plant.advance(x, xi, lines.arriving(k), lines.reference(k))
    ticks = loop.ticks.period(k, sent, p, lines.arriving(k), lines.reference(k))
    return loop.plant.advance_ticks(x, xi, ticks)


def run_loop(loop: _Loop, built: KernelBuilt, duration: float) -> DelayRun:
    """Run the loop for ``duration`` s (whole periods); the logs of a
    :class:`~armlab.simulation.delay.DelayRun`."""
    if isinstance(loop, ImpedanceLoop):
        return run_impedance_loop(loop, _watches(built), duration)
    start = time.perf_counter()
    T, n = loop.cfg.period, loop.arm.n
    K = int(round(duration / T))
    lines, plant = _Lines(loop), loop.plant
    x = lines.x0.copy()
    xi = initial_xi(loop.robot.r0, plant.gain, n)
    s = None if loop.scheme is None else loop.scheme.initial_state(lines.x0, lines.record)
    prev = (loop.sensor.initial_reading_error(loop.arm.q0)
            if isinstance(loop.sensor, EncoderSensor) else None)
    sent, watches = lines.record, _watches(built)
    xs, applied, dist = [x.copy()], [], []
    stop = None
    for k in range(K):
        y, prev = _measure(loop, k, x, prev)
        p, d, tau = _remote_step(loop, s, _remote_reads(loop, lines, k, y), sent, k * T)
        lines.tau.append(tau)
        lines.pred.append(p)
        dist.append(d)
        if not np.all(np.isfinite(tau)):
            stop = (k * T, (COMMAND_WATCH, f"{COMMAND_WATCH} is not finite", False))
            lines.tau.pop(), lines.pred.pop(), dist.pop()
            break
        ok, app = _advance(loop, lines, k, x, xi, sent, p)
        sent = tau
        stop = period_stop(watches, (k + 1) * T, x, ok)
        if stop is not None:
            break
        applied.append(app)
        xs.append(x.copy())
    return _collect(loop, xs, lines, applied, dist, stop, duration,
                    time.perf_counter() - start)


def _collect(loop, xs, lines, applied, dist, stop, duration, wall) -> DelayRun:
    """The logs as the diagram's loggers hold them (a sample per t_k; held torques
    re-timed to the start of their hold)."""
    T, n = loop.cfg.period, loop.arm.n
    K = len(xs) - 1
    t = np.arange(K + 1) * T
    x = np.array(xs)
    outcome = stop_outcome(stop, duration, wall)
    empty = np.zeros((0, n))
    pred = np.array(lines.pred[:K]) if K else np.zeros((0, 2 * n))
    run = DelayRun(outcome, t, x, loop.arm.path.sample_many(t)[0], t[:K],
                   np.array(lines.tau[:K]) if K else empty,
                   np.array(applied[:K]) if K else empty, pred, wall,
                   integrator=loop.plant.describe_scheme(),
                   steps=K * loop.plant.substeps)
    if loop.scheme is not None and loop.cfg.remote.correction.kind != "seed":
        run.disturbance = np.array(dist[:K]) if K else empty
    return run


def run_kernel(cfg: DelayConfig, duration: float, path=None) -> tuple[DelayRun, KernelBuilt]:
    """Build and run the loop of ``cfg`` on the compiled path (module docstring).

    Raises:
        ArmlabInputError: the config has a part the compiled path does not cover
            (:func:`unsupported`), or the duration is not whole periods.
    """
    loop, built = prepare(cfg, path, duration)
    return run_loop(loop, built, duration), built


__all__ = ["KernelBuilt", "prepare", "run_kernel", "run_loop", "unsupported"]
