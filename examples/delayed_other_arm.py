"""The same delayed loop on an arm of your own: any serial arm given by its URDF
===============================================================================

The plant, the controller's model and the predictor are all read from the URDF
(the chain from ``--base`` to ``--tip``); the desired path is a joint-space quintic
inside the joint limits (:func:`armlab.paths.pick_place.joint_space_path`).
Here the arm is the UR5-like 6-DOF ``examples/data/lab6.urdf``: the delay-free loop
above, the loop with a 0.3 s input delay and the roll-out predictor below.

Run it as a script (``--html PATH`` also writes a replay page of the delayed run)::

    python examples/delayed_other_arm.py --urdf examples/data/lab6.urdf --delay 0.3
"""

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from armlab.diagrams.delay_config import DelayConfig  # noqa: E402
from armlab.experiments.delay_run import DelayRunConfig, run_delay  # noqa: E402
from armlab.models.options import ModelOptions  # noqa: E402

try:
    HERE = Path(__file__).resolve().parent
except NameError:  # sphinx-gallery runs the script without __file__, in its folder
    HERE = Path.cwd()
LAB6 = HERE / "data" / "lab6.urdf"


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.partition("\n")[0])
    p.add_argument("--urdf", default=str(LAB6), help="the arm's URDF")
    p.add_argument("--base", default=None, help="base link (default: the URDF's root)")
    p.add_argument("--tip", default=None, help="tip link (default: the end of its chain)")
    p.add_argument("--delay", type=float, default=0.3, help="input delay D, s")
    p.add_argument("--duration", type=float, default=6.0, help="simulated seconds")
    p.add_argument("--out", default="results/examples", help="folder for the figure")
    p.add_argument("--html", default=None, help="also write a replay page of the delayed run")
    args = p.parse_args(argv)
    options = ModelOptions(urdf=args.urdf, base=args.base, tip=args.tip)
    fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for ax, (label, delay, predictor) in zip(axes, (("delay-free", 0.0, "none"),
                                                    ("predictor", args.delay, "rollout"))):
        r = run_delay(DelayRunConfig(DelayConfig.of(delay, predictor, options=options),
                                     args.duration))
        err = r.run.q_des - r.run.x[:, :r.run.q_des.shape[1]]
        ax.plot(r.run.t, err)
        ax.set_title(f"{r.built.handles.chain.label}, {label} (D = {delay:g} s): "
                     f"{r.status}, max |e| {np.abs(err).max():.3g} rad")
        ax.set_ylabel("q_des - q (rad)")
    if args.html:
        print(r.write_replay(args.html).path)  # self-contained, opens offline
    axes[-1].set_xlabel("t (s)")
    fig.tight_layout()
    out = Path(args.out) / "delayed_other_arm.png"
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=90)
    print(out)


# %%
# The delay-free loop and the delayed loop with the roll-out predictor, on the
# 6-DOF arm of ``examples/data/lab6.urdf``.

if __name__ == "__main__":
    main()
