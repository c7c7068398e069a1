"""``armlab energy optimize --on-plant`` and ``armlab energy compare-on-plant``: the
energy measured on the realistic plant (:mod:`armlab.experiments.energy_on_plant`,
``energy_on_plant_compare``, ``energy_on_plant_seeds``)."""

from __future__ import annotations

import numpy as np

from armlab.commands.energy_common import (
    es_settings_of,
    optimized,
    plant_of,
    setup_of,
)
from armlab.commands.options import emit


def run_optimize_on_plant(args) -> int:
    from armlab.experiments.energy_on_plant import OnPlantConfig, run_optimize_on_plant

    plant, tracking = plant_of(args)
    es = es_settings_of(args)
    config = OnPlantConfig(args.method, setup_of(args), plant, tracking, args.seed, args.workers,
                           args.generations, args.population, args.tol_fun, args.starts, es)
    result = optimized(args, run_optimize_on_plant, config,
                        f"{args.method} on the plant")

    def f(x, fmt=".4f"):
        return "n/a" if x is None else format(x, fmt)

    text = "\n".join([
        f"{args.method} on the plant: E = {f(result['plant_energy_J'])} J measured "
        f"(nominal {f(result['nominal_energy_J'])} J, saving {f(result['saving_pct'], '.2f')} %);"
        f" the seed's model says {result['model_energy_J']:.4f} J",
        f"B = {np.array2string(np.asarray(result['B']), precision=5)}",
        f"tracking max |e| {f(result['tracking_max_abs_error_rad'], '.2e')} rad, saturated: "
        f"{result['saturated']}; {result['evaluations']} evaluations, "
        f"{result['wall_s']:.2f} s wall",
    ])
    emit(args, result, text)
    return 0


def run_compare_on_plant(args) -> int:
    from armlab.experiments.energy_on_plant_compare import (
        CompareConfig,
        run_compare_on_plant,
    )

    plant, tracking = plant_of(args)
    config = CompareConfig(setup_of(args), plant, tracking, args.seed, args.starts)
    if args.noise_seeds is not None:
        return _run_noise_seeds(args, config)
    r = run_compare_on_plant(config)
    if args.out is not None:
        r.write(args.out)
    result = r.to_json()

    def f(x, fmt=".4f"):
        return "n/a" if x is None else format(x, fmt)

    pl = result["plant"]["plant"]
    lines = [f"on the plant: friction {pl['viscous_Nms_rad']:g} N m s/rad + {pl['coulomb_Nm']:g}"
             f" N m, URDF damping {'on' if pl['urdf_damping'] else 'off'}, saturation "
             f"{'on' if pl['saturate'] else 'off'}, payload {pl['payload_kg']:g} kg, velocity "
             f"noise {pl['velocity_noise_rad_s']:g} rad/s (gap %: to the plant optimum, "
             "executed noise-free)",
             f"{'row':<22}{'plant E (J)':>12}{'model E':>10}{'oracle E':>10}{'gap %':>9}"
             f"{'max|e| rad':>12}{'evals':>7}{'wall s':>8}"]
    for x in result["rows"]:
        lines.append(f"{x['name']:<22}{f(x['plant_energy_J']):>12}{x['model_energy_J']:>10.4f}"
                     f"{x['oracle_energy_J']:>10.4f}{f(x['gap_to_plant_optimum_pct'], '.3f'):>9}"
                     f"{f(x['tracking_max_abs_error_rad'], '.2e'):>12}{x['evaluations']:>7}"
                     f"{x['wall_s']:>8.2f}")
    oc = result["oracle_check"]
    lines.append(f"oracle check: model {oc['model_energy_J']:.4f} J, executed "
                 f"{oc['executed_energy_J']:.4f} J ({100 * oc['relative_difference']:+.3f} %); "
                 f"ES within 1 % of the plant optimum: {result['es_within_1pct_of_plant_optimum']}")
    emit(args, result, "\n".join(lines))
    return 0


def _run_noise_seeds(args, compare) -> int:
    from armlab.experiments.energy_on_plant_seeds import (
        NoiseSeedsConfig,
        run_noise_seeds,
    )

    config = NoiseSeedsConfig(compare, args.noise_seeds, args.workers)
    result = optimized(args, run_noise_seeds, config, "noise seeds", args.noise_seeds)
    es, mo = result["es"], result["model_optimum"]
    lines = [f"ES on the plant, velocity noise {result['velocity_noise_rad_s']:g} rad/s, noise "
             f"seeds 0..{es['seeds'] - 1} (gap %: to the plant optimum "
             f"{result['plant_optimum']['energy_J']:.4f} J, executed noise-free)",
             f"gap %: median {es['median_gap_pct']:.3f}, 90th percentile "
             f"{es['p90_gap_pct']:.3f}, min {es['min_gap_pct']:.3f}, max {es['max_gap_pct']:.3f}",
             f"below the model optimum executed ({mo['gap_to_plant_optimum_pct']:.3f} %) in "
             f"{100 * es['fraction_below_model_optimum']:.0f} % of the seeds",
             f"on the noisy plant itself (mean of repeats), ES's B measures "
             f"{es['median_es_minus_plant_optimum_on_noisy_plant_J']:+.3f} J (median) against"
             f" the noise-free optimum's, less in "
             f"{100 * es['fraction_below_plant_optimum_on_noisy_plant']:.0f} % of the seeds",
             "seed gaps %: " + ", ".join(f"{x['seed']}: {x['gap_to_plant_optimum_pct']:.3f}"
                                         for x in es["runs"])]
    emit(args, result, "\n".join(lines))
    return 0
