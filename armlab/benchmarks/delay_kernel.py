"""``armlab bench delay-kernel``: the 6 s delayed closed loop on the compiled path
(:mod:`armlab.simulation.delay_kernel`) beside the Drake diagram.

For each case, each backend runs the loop ``--repeat`` times; ``wall_s`` is the
simulation's wall time (the diagram's ``Simulator.AdvanceTo``; the kernel's
per-period loop), ``build_s`` the build before it, each as min and median.
``realtime_factor`` is 6 s over the minimum simulation wall; ``speedup`` the
diagram's minimum over the kernel's. ``predictor_floor_s`` is what the remote
predictor's steps alone cost over the run (the scheme's ``step`` timed on its own,
best of ``--repeat``, times the run's periods): the part of the kernel's time that
the robot side's compilation cannot remove.

Cases: ``seed`` (the seed's design and roll-out, exact models), ``robust`` (the
robust design, exact models), ``robust_realistic`` (friction 0.5 N m s/rad + 0.3 N m,
saturation, remote links +20 %, a 1 kg payload: a stiff plant, the kernel's
linearly implicit Euler), ``robot_realistic`` (a point of the robot box,
``armlab/batch/specs/robot-box.toml``: that friction and saturation, the actuators'
rotor inertia in the plant and the robot's model, remote links +20 %, the robot's -10 %,
14-bit encoders read at 1 kHz with 1e-4 rad noise, the packet network both ways
(0.2 s latency, 0.2 s uniform jitter, 5 % loss with bursts, a 2.5 s clock offset
estimated, a plan of 20 along the path), D = 1 s, D_o = 0.5 s: the kernel at the
robot's ticks).
"""

from __future__ import annotations

import time

import numpy as np

from armlab.benchmarks import Option

NAME = "delay-kernel"
HELP = "6 s delayed closed loop: compiled kernel vs Drake diagram (min/median wall, speed-up)"
OPTIONS = (Option("--repeat", 5, "positive_int", "runs per backend and case (default 5)"),)
DURATION_S = 6.0


def _robot_realistic():
    """The ``robot_realistic`` case (module docstring)."""
    from dataclasses import replace

    from armlab.diagrams.delay_config import DelayConfig
    from armlab.diagrams.delay_parts import Network
    from armlab.diagrams.delay_robot_side import RobotSensing
    from armlab.models.network import Link

    case = DelayConfig.of(1.0, design="robust", output_delay=0.5, friction=(0.5, 0.3),
                          saturate=True, rotor_inertia="auto", model_rotor_inertia="auto",
                          model_error=0.2, robot_model_error=-0.1, start_hold=1.0)
    link = Link(latency=0.2, jitter="uniform", jitter_s=0.2, loss=0.05, burst_enter=0.01,
                burst_leave=0.5)
    net = Network(up=link, down=link, clock_offset=2.5, plan=20)
    return case.replace(timing=replace(case.timing, network=net),
                        robot=replace(case.robot, sensing=RobotSensing(noise=1e-4)))


def _cases() -> dict:
    from armlab.diagrams.delay_config import DelayConfig

    return {"seed": DelayConfig.of(1.0),
            "robust": DelayConfig.of(1.0, design="robust"),
            "robust_realistic": DelayConfig.of(1.0, design="robust", friction=(0.5, 0.3),
                                               saturate=True, model_error=0.2,
                                               payload_kg=1.0),
            "robot_realistic": _robot_realistic()}


def _time_backend(case, backend: str, repeat: int) -> dict:
    from armlab.diagrams.delay import make_delay_diagram
    from armlab.simulation.delay_kernel import prepare, run_loop
    from armlab.simulation.delay import simulate_delay

    walls, builds = [], []
    for _ in range(repeat):
        start = time.perf_counter()
        if backend == "kernel":
            loop, built = prepare(case)
            builds.append(time.perf_counter() - start)
            walls.append(run_loop(loop, built, DURATION_S).wall_s)
        else:
            built = make_delay_diagram(case)
            builds.append(time.perf_counter() - start)
            walls.append(simulate_delay(built, DURATION_S).wall_s)
    return {"wall_s": {"min": min(walls), "median": float(np.median(walls))},
            "build_s": {"min": min(builds), "median": float(np.median(builds))},
            "realtime_factor": DURATION_S / min(walls)}


def _predictor_floor(case, repeat: int) -> float:
    from armlab.benchmarks.predictor import time_steps
    from armlab.simulation.delay_kernel import prepare

    loop, _ = prepare(case)
    if loop.scheme is None:
        return 0.0
    x0 = np.concatenate([loop.arm.q0, np.zeros(loop.arm.n)])
    periods = int(round(DURATION_S / case.period))
    return periods * time_steps(loop.scheme, x0, loop.remote.record, 200, repeat)


def run(repeat: int = 5) -> dict:
    from armlab.simulation.delay_kernel import prepare, run_loop

    first = time.perf_counter()
    loop, built = prepare(_cases()["robust"])  # Numba's start-up, the cached kernels
    run_loop(loop, built, 0.1)
    out = {"duration_s": DURATION_S, "repeat": repeat,
           "kernel_first_use_s": time.perf_counter() - first, "cases": {}}
    for key, case in _cases().items():
        row = {b: _time_backend(case, b, repeat) for b in ("diagram", "kernel")}
        row["speedup"] = row["diagram"]["wall_s"]["min"] / row["kernel"]["wall_s"]["min"]
        row["predictor_floor_s"] = _predictor_floor(case, repeat)
        out["cases"][key] = row
    out["realtime_target"] = 200.0
    return out
