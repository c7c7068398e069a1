"""The figures a run writes: one delayed run and one BaLSI run, as ``--out`` holds them
====================================================================================

``armlab delay run`` and ``armlab balsi run`` write their figures (PNG), their JSON and
their logs under ``--out``; this script makes the same two runs through the Python API
(:func:`armlab.experiments.delay_run.run_delay`, :func:`armlab.experiments.balsi.run_balsi`)
and shows every figure they wrote, with its file name. The delayed run is the robust
design on Baxter's pick-and-place path with a 1 s input delay and a +10 % link-mass error
in the remote model; the BaLSI run is the two-link regulation case of Sec. 4.3.

The same folders from the command line::

    armlab delay run --delay 1 --design robust --model-error 0.1 --out results/delay
    armlab balsi run --case regulation --out results/balsi
"""

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.image as mpimg  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402

from armlab.diagrams.delay_config import DelayConfig  # noqa: E402
from armlab.experiments.balsi import BalsiConfig, run_balsi  # noqa: E402
from armlab.experiments.delay_run import DelayRunConfig, run_delay  # noqa: E402


def show(folder: Path) -> list[Path]:
    """Draw every PNG under ``folder`` in its own figure, titled with its file name."""
    pngs = sorted(folder.glob("*.png"))
    for png in pngs:
        image = mpimg.imread(png)
        h, w = image.shape[:2]
        fig = plt.figure(figsize=(8, 8 * h / w))
        ax = fig.add_axes((0, 0, 1, 0.95))
        ax.imshow(image)
        ax.set_axis_off()
        fig.suptitle(f"{folder.name}/{png.name}", fontsize=10)
    return pngs


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.partition("\n")[0])
    p.add_argument("--duration", type=float, default=None,
                   help="simulated seconds of each run (default: each run's own)")
    p.add_argument("--out", default="results/examples", help="folder for the runs")
    args = p.parse_args(argv)
    out = Path(args.out)
    delay = run_delay(DelayRunConfig(DelayConfig.of(1.0, design="robust", model_error=0.1),
                                     args.duration))
    delay.write(out / "delay")
    balsi = run_balsi(BalsiConfig(case="regulation", duration=args.duration))
    balsi.write(out / "balsi")
    for folder in (out / "delay", out / "balsi"):
        for png in show(folder):
            print(png)
    return delay, balsi


# %%
# Every figure of the two runs, as the folders hold them: the delayed run's tracking
# errors, joint paths, torques and prediction error; BaLSI's states, estimates and
# events.

if __name__ == "__main__":
    main()
