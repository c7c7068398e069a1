"""``armlab bench es --on-plant``: ES on the executed motion to convergence.

One executed 8 s motion per ES iteration on the realistic plant (URDF damping,
friction, saturation; payload and velocity noise as asked). Reports: the compiled
motion's cost (best of 5, and its share of the ES wall time), the iterations,
evaluations (design probes and noise repeats included) and wall time of ES (design +
loop, best of ``repeat``), the plant energy at the estimate against the oracle (SNOPT
on the friction-aware model of the plant, its B executed) and B*_model's (SNOPT on the
seed's model, executed). Targets: ES within 1 % of the oracle, <= 180 s.
"""

from __future__ import annotations

import time

from armlab.errors import ArmlabInputError


def parse_plant(friction: str, payload: str, noise: str):
    """The bench's plant options (strings) as a PlantConfig."""
    from armlab.models.realistic_plant import PlantConfig

    try:
        fr = [float(x) for x in friction.split(",")]
        kg, sigma = float(payload), float(noise)
    except ValueError:
        raise ArmlabInputError(f"plant options must be numbers, got friction {friction!r}, "
                               f"payload {payload!r}, noise {noise!r}") from None
    if len(fr) != 2:
        raise ArmlabInputError(f"--friction takes VISCOUS,COULOMB, got {friction!r}")
    return PlantConfig(viscous=fr[0], coulomb=fr[1], payload_kg=kg, noise=sigma)


def run_on_plant(repeat: int = 1, friction: str = "0.5,0.3", payload: str = "0",
                 noise: str = "0") -> dict:
    from armlab.benchmarks import time_call
    from armlab.diagrams.executed_motion import ExecutedMotion
    from armlab.experiments.energy_on_plant import es_on_plant
    from armlab.optimization.energy import EnergyCost
    from armlab.optimization.nlp import solve_nlp
    from armlab.optimization.plant_energy import FrictionAwareEnergyCost

    start = time.perf_counter()
    plant = parse_plant(friction, payload, noise)
    motion = ExecutedMotion(plant)
    B0 = motion.trajectory.B
    motion.energy(B0)
    per_motion = time_call(lambda: motion.energy(B0), 5, number=1)
    oracle = FrictionAwareEnergyCost.of_plant(motion.plant)
    ref = solve_nlp(oracle, seed=0, starts=8)
    model = solve_nlp(EnergyCost(), seed=0, starts=8)
    clean = motion if plant.noise == 0 else ExecutedMotion(
        parse_plant(friction, payload, "0"))
    E_star = clean.energy(ref["B"])
    E_model = clean.energy(model["B"])
    runs = []
    for _ in range(max(1, repeat)):
        B, rec, _ = es_on_plant(motion, progress=None)
        runs.append({"B": B.tolist(), "iterations": rec["iterations"],
                     "evaluations": rec["evaluations"], "stopped_by": rec["stopped_by"],
                     "wall_s": rec["wall_s"], "plant_energy_J": clean.energy(B),
                     "tol_E": rec["tol_E"], "cost_noise_sigma_J": rec["cost_noise_sigma_J"]})
    best = min(runs, key=lambda r: r["wall_s"])
    gap = 100.0 * (best["plant_energy_J"] - E_star) / E_star
    return {
        "plant": plant.describe(), "motion_s": per_motion,
        "motion_share_of_es_wall": per_motion * best["evaluations"] / best["wall_s"],
        "es": best, "es_wall_s": best["wall_s"], "es_wall_s_runs": [r["wall_s"] for r in runs],
        "es_iterations": best["iterations"], "es_evaluations": best["evaluations"],
        "es_plant_energy_J": best["plant_energy_J"],
        "plant_optimum": {"B": ref["B"].tolist(), "oracle_model_energy_J":
                          oracle.energy(ref["B"]), "plant_energy_J": E_star,
                          "wall_s": ref["wall_s"]},
        "model_optimum": {"B": model["B"].tolist(), "plant_energy_J": E_model,
                          "gap_to_plant_optimum_pct": 100.0 * (E_model - E_star) / E_star},
        "es_gap_to_plant_optimum_pct": gap,
        "targets": {"es_gap_pct": 1.0, "es_wall_s": 180.0},
        "targets_met": {"es_gap_pct": gap <= 1.0, "es_wall_s": best["wall_s"] <= 180.0},
        "wall_s": time.perf_counter() - start,
    }
