"""Report step: energy on the robot (beyond the seed: its future work, friction and
real-time optimization): ES on the executed motion against the model's optimum on a
plant with friction, damping and saturation."""

from __future__ import annotations

from armlab.experiments.energy_on_plant_compare import (
    CompareConfig,
    run_compare_on_plant,
)
from armlab.io import write_result_json
from armlab.models.realistic_plant import PlantConfig
from armlab.reproduce import Row, StepResult

ORDER = 25
TITLE = "Energy on the robot: ES on executed motions (beyond the seed)"
#: wall seconds (--fast, full) on the project's 2-core machine, each measured in one
#: run of the whole job (load ~2, Numba's kernels cached; a first run compiles them)
ESTIMATE_S = (6.1, 21.5)

#: (viscous N m s/rad, Coulomb N m, payload kg): two friction levels, with and without
#: a payload (--fast: the heavier friction only)
PLANTS = ((0.1, 0.05, 0.0), (0.5, 0.3, 0.0), (0.5, 0.3, 1.0))


def run(out_dir, fast: bool) -> StepResult:
    rows, data = [], {}
    for viscous, coulomb, payload in PLANTS[1:2] if fast else PLANTS:
        plant = PlantConfig(viscous=viscous, coulomb=coulomb, payload_kg=payload)
        r = run_compare_on_plant(CompareConfig(plant=plant))
        key = f"friction {viscous:g},{coulomb:g}, payload {payload:g} kg"
        data[key] = r.to_json()
        write_result_json(out_dir /
                          f"compare_{viscous:g}_{coulomb:g}_{payload:g}.json", r.to_json())
        cmd = (f"armlab energy compare-on-plant --friction {viscous:g},{coulomb:g}"
               + (f" --payload {payload:g}" if payload else ""))
        model, es, oracle = (r.row(n) for n in ("model-optimum", "es-on-plant",
                                                  "plant-optimum"))

        def gap(row):
            return 100.0 * (row["plant_energy_J"] - oracle["plant_energy_J"]) / \
                oracle["plant_energy_J"]

        rows.append(Row(f"ES on the executed motion vs the model optimum, {key}",
                        "future work: friction, real-time optimization",
                        f"ES {es['plant_energy_J']:.3f} J ({gap(es):.3f} % from the plant's "
                        f"optimum, {es['evaluations']} executed motions); model optimum "
                        f"executed {model['plant_energy_J']:.3f} J ({gap(model):.2f} %)",
                        cmd, "the model optimum is the SNOPT optimum of the seed's model; "
                        "the plant's optimum is SNOPT on the friction-aware model, which "
                        "only the simulation knows"))
    return StepResult(TITLE, rows, [], data=data)
