"""Extremum seeking (Fig. 2.7) on the energy map B -> E(B) of (2.24)
==================================================================

Builds the ES diagram (the ExtremumSeeker LeafSystem in a loop with a StaticMap of the
compiled energy cost), runs it to its stopping rule and plots E and the estimates.

Run it as a script::

    python examples/es_energy_map.py --max-iterations 2000
"""

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from armlab.simulation.extremum_seeking import run_es  # noqa: E402
from armlab.optimization.energy import EnergyCost  # noqa: E402
from armlab.optimization.es_design import DEFAULT_AMPLITUDE  # noqa: E402
from armlab.optimization.extremum_seeking import es_design_for, estimate_map_scales  # noqa: E402
from armlab.optimization.trajectory import B_MAX, B_MIN, denormalize, normalize  # noqa: E402


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.partition("\n")[0])
    p.add_argument("--max-iterations", type=int, default=2000)
    p.add_argument("--out", default="results/examples", help="folder for the figure")
    args = p.parse_args(argv)
    cost = EnergyCost()  # Baxter's right arm, the seed's S-curve, S1 spring on

    def energy(Bn):
        return cost.energy(denormalize(Bn))

    B0, lo, hi = normalize(cost.trajectory.B), normalize(B_MIN), normalize(B_MAX)
    scales = estimate_map_scales(energy, B0, lo, hi, DEFAULT_AMPLITUDE["averaged"], "log")
    design = es_design_for(B0, lo, hi, scales, max_iterations=args.max_iterations)
    r = run_es(design, energy)
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    a1.plot(r.history_E, lw=0.6, label="E(l), probes")
    a1.plot(r.history_mean, label="running mean")
    a1.set_ylabel("E (J)")
    a1.set_title(f"ES: {energy(B0):.3f} J -> {energy(r.B_hat):.3f} J in {r.iterations} "
                 f"iterations ({r.stopped})")
    a1.legend()
    a2.semilogy(r.history_B_hat)
    a2.set_ylabel("B_n estimates")
    a2.set_xlabel("iteration l")
    fig.tight_layout()
    out = Path(args.out) / "es_energy_map.png"
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=90)
    print(out, f"E = {energy(r.B_hat):.4f} J")


# %%
# The energy of each probe and its running mean (top), the normalized rates (bottom).

if __name__ == "__main__":
    main()
