"""``armlab bench executed-motion``: the cost and accuracy of one executed 8 s motion.

Reports the compiled motion's wall time (best of 5; without and with velocity noise,
whose draws are part of the cost), the kernel's share (the rest is the Python around
it), the accuracy study of its step (energy at 1, 2, 4, 16 implicit steps per servo
period against 64, on the nominal and the seed model's fast optimum) and, with
``--drake``, the MultibodyPlant reference (Radau3 at 1e-6, error-controlled): its wall
time and the relative energy difference, on the nominal motion.
"""

from __future__ import annotations

import time

import numpy as np

from armlab.benchmarks import Option

NAME = "executed-motion"
HELP = "one executed S-curve on the realistic plant: wall time, step accuracy, vs Drake"
OPTIONS = (
    Option("--friction", "0.5,0.3", "str", "viscous,Coulomb friction", metavar="V,C"),
    Option("--payload", "0", "str", "payload, kg", metavar="KG"),
    Option("--drake", False, "flag", "also the MultibodyPlant reference (about 40 s)"),
)

#: the seed model's optimum (SNOPT), a fast motion
B_FAST = np.array([0.0068, 0.0069, 0.1372, 0.0069, 0.1383, 0.0531, 0.0225])


def run(friction: str = "0.5,0.3", payload: str = "0", drake: bool = False) -> dict:
    from dataclasses import replace

    from armlab.benchmarks import time_call
    from armlab.benchmarks.es_on_plant import parse_plant
    from armlab.controllers.tracking_kernels import executed_motion_kernel
    from armlab.diagrams.executed_motion import (
        SPEED_BOUND,
        ExecutedMotion,
        TrackingConfig,
    )

    start = time.perf_counter()
    plant = parse_plant(friction, payload, "0")
    motion = ExecutedMotion(plant)
    B0 = motion.trajectory.B
    motion.energy(B0)
    per_motion = time_call(lambda: motion.energy(B0), 5, number=1)
    noisy = ExecutedMotion(replace(plant, noise=0.005))
    noisy.energy(B0)
    per_noisy = time_call(lambda: noisy.energy(B0), 5, number=1)
    # the kernel alone, inputs prepared
    n, p, g, tr = motion.n, motion.plant, motion.gains, motion.trajectory
    bufs = [np.empty(n) for _ in range(3)] + [np.empty(4)] + [np.zeros((0, n))] * 4
    args = (motion._ctrl_chain, motion._ctrl_spring, motion._ctrl_site, p.chain, p.extra,
            tr.A, B0, tr.C, tr.D, g.kp, g.kd, g.ki, motion.z0, motion.limits, True, True,
            motion.tracking.period, 1, motion.K, np.empty((0, n)), 0.0, 0, SPEED_BOUND, False,
            *bufs)
    kernel = time_call(lambda: executed_motion_kernel(*args), 5, number=1)
    study = {}
    for name, B in (("nominal", B0), ("fast", B_FAST)):
        E = {s: ExecutedMotion(plant, TrackingConfig(substeps=s)).energy(B)
             for s in (1, 2, 4, 16, 64)}
        study[name] = {f"substeps_{s}": {"energy_J": e, "relative_to_64": e / E[64] - 1}
                       for s, e in E.items()}
    out = {"plant": plant.describe(), "servo_periods": motion.K,
           "motion_s": per_motion, "motion_with_noise_s": per_noisy, "kernel_s": kernel,
           "kernel_share": kernel / per_motion, "step_study": study,
           "motions_per_s": 1.0 / per_motion}
    if drake:
        from armlab.simulation.executed_motion import run_drake_motion

        a = motion.run(B0)
        b = run_drake_motion(motion, B0)
        out["drake"] = {"wall_s": b.wall_s, "energy_J": b.energy_J, "status": b.status,
                        "compiled_energy_J": a.energy_J,
                        "relative_difference": a.energy_J / b.energy_J - 1,
                        "tracking_error_difference_rad": float(np.abs(
                            a.per_joint_max_error_rad - b.per_joint_max_error_rad).max()),
                        "speedup": b.wall_s / per_motion, "integrator": b.logs}
    out["wall_s"] = time.perf_counter() - start
    return out
