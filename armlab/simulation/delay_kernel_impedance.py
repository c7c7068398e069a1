"""The impedance baseline's delayed loop without a Drake diagram: the path sent ahead
and the robot's joint impedance, compiled (:mod:`armlab.simulation.delay_kernel` drives
the predictor designs; this module the baseline, on the same robot side).

Every period Ts, at t_k = k Ts, in the diagram's order
(:func:`armlab.diagrams.delay_stages.add_impedance`):

1. the remote side sends the desired path's sample D^ ahead,
   [q_d; qd_d; qdd_d](t_k + D^) (:func:`~armlab.controllers.feedback_linearization.desired_vector`,
   what the diagram's :class:`~armlab.controllers.feedback_linearization.DesiredTrajectorySource`
   outputs); no torque crosses the delay;
2. the line (the diagram's DiscreteTimeDelay of N = D / Ts updates) hands the robot
   the sample sent at t_{k-N}, held over [t_k, t_k + Ts); the rest state [q0; 0; 0]
   before the first arrival;
3. the robot side over the period, compiled: the joint impedance
   (:func:`armlab.models.kernels.delay_plant.impedance_into`, the law of
   :class:`~armlab.controllers.local_loop.LocalImpedance` with the gains of
   :func:`~armlab.diagrams.delay_stages.impedance_gains`), saturation, the plant; the
   divergence watches at t_{k+1}.

The remote's measurement has no reader in this design (its sensor noise changes
nothing). The logs are sampled as the diagram's loggers sample them: the commanded
torque is the impedance's output at t_{k+1} under the sample held over the period
(before saturation), the applied one after it.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from armlab.controllers.feedback_linearization import desired_vector
from armlab.diagrams import delay_stages as stages
from armlab.diagrams.delay_config import DelayConfig
from armlab.simulation.delay_kernel_plant import KernelPlant
from armlab.diagrams.delay_record import build_record, delay_handles
from armlab.simulation.delay import DelayRun
from armlab.simulation.simulate import period_stop, stop_outcome


@dataclass
class ImpedanceLoop:
    """The baseline's parts of one run: the arm, the robot side's values, the compiled
    robot side, the line's rest content, and the send-ahead D^ (s)."""

    cfg: DelayConfig
    arm: object
    robot: object
    plant: KernelPlant
    rest: np.ndarray
    ahead: float


def prepare_impedance(cfg: DelayConfig, path, built_of) -> tuple[ImpedanceLoop, object]:
    """The baseline's parts, from the diagram's stages, and its record;
    ``built_of(config, handles, limits)`` makes the
    :class:`~armlab.simulation.delay_kernel.KernelBuilt`."""
    arm = stages.resolve_arm(cfg, path)
    plant = KernelPlant(cfg, arm)
    robot = stages.robot_side(cfg, arm, plant.holding_torque)
    stiffness, damping = stages.impedance_gains(cfg, arm, robot)
    plant.set_impedance(cfg, robot, stiffness, damping, arm.path)
    rest = stages.impedance_rest(arm)
    remote = stages.Remote(u_init=rest)
    x0 = np.concatenate([arm.q0, np.zeros(arm.n)])
    config = build_record(cfg, arm, plant.holding_torque, robot, remote)
    config["network"] = None
    handles = delay_handles(arm, plant.holding_torque, robot, remote, x0)
    loop = ImpedanceLoop(cfg, arm, robot, plant, rest, float(cfg.assumed))
    return loop, built_of(config, handles, plant.limits)


def run_impedance_loop(loop: ImpedanceLoop, watches, duration: float) -> DelayRun:
    """Run the baseline for ``duration`` s (whole periods) under ``watches`` (on
    (t, x)); the logs of a :class:`~armlab.simulation.delay.DelayRun`."""
    start = time.perf_counter()
    T, n, N = loop.cfg.period, loop.arm.n, loop.cfg.timing.steps
    K = int(round(duration / T))
    plant, path = loop.plant, loop.arm.path
    x = np.concatenate([loop.arm.q0, np.zeros(n)])
    xi, none = np.zeros(n), np.zeros(n)
    sent, xs, commanded, applied = [], [x.copy()], [], []
    stop = None
    for k in range(K):
        sent.append(desired_vector(path, k * T + loop.ahead))
        ref = sent[k - N] if k >= N else loop.rest
        ok, app = plant.advance(x, xi, none, ref)
        stop = period_stop(watches, (k + 1) * T, x, ok)
        if stop is not None:
            break
        commanded.append(plant.impedance_torque(x, ref))
        applied.append(app)
        xs.append(x.copy())
    return _collect(loop, xs, commanded, applied, stop, duration,
                    time.perf_counter() - start)


def _collect(loop, xs, commanded, applied, stop, duration, wall) -> DelayRun:
    """The logs as the diagram's loggers hold them (a sample per t_k; held torques
    re-timed to the start of their hold; no prediction)."""
    T, n = loop.cfg.period, loop.arm.n
    K = len(xs) - 1
    t = np.arange(K + 1) * T
    outcome = stop_outcome(stop, duration, wall)
    empty = np.zeros((0, n))
    return DelayRun(outcome, t, np.array(xs), loop.arm.path.sample_many(t)[0], t[:K],
                    np.array(commanded) if K else empty, np.array(applied) if K else empty,
                    np.zeros((K, 0)), wall, integrator=loop.plant.describe_scheme(),
                    steps=K * loop.plant.substeps)


__all__ = ["ImpedanceLoop", "prepare_impedance", "run_impedance_loop"]
