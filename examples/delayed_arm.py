"""The delayed 7-DOF arm of Chapter 3, with and without the predictor (3.7)
===========================================================================

Builds the diagram X -> predictor -> kappa -> DiscreteTimeDelay -> plant twice (once
without the predictor), simulates each with Drake's Simulator, and plots the tracking
error of every joint: with the roll-out predictor the arm tracks the pick-and-place
path through a 0.5 s input delay; without it the loop diverges (the uncompensated
loop's delay margin is 0.13 s with these gains).

Run it as a script (the gallery runs it with the flags below)::

    python examples/delayed_arm.py --delay 0.5 --duration 6 --out results/examples
"""

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from pydrake.systems.analysis import Simulator  # noqa: E402

from armlab.diagrams.delay import make_delay_diagram  # noqa: E402
from armlab.diagrams.delay_config import DelayConfig  # noqa: E402


def run(predictor: str, delay: float, duration: float):
    """Simulate one loop; returns (t, tracking error (K, 7)). A loop that blows up is
    stopped when its state leaves +-10 rad (the library's runner does this for you:
    armlab.simulation.delay.simulate_delay)."""
    built = make_delay_diagram(DelayConfig.of(delay, predictor))
    sim = Simulator(built.diagram, built.initial_context())
    sim.get_mutable_integrator().set_target_accuracy(1e-6)
    t = 0.0
    while t < duration:
        t = min(t + 0.1, duration)
        sim.AdvanceTo(t)
        if np.abs(built.diagram.GetOutputPort("state").Eval(sim.get_context())).max() > 10:
            break
    log = built.log("state", sim.get_context())
    q = log.data()[:7].T
    q_des = built.handles.path.sample_many(log.sample_times())[0]
    return log.sample_times(), q_des - q


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.partition("\n")[0])
    p.add_argument("--delay", type=float, default=0.5, help="input delay D, s")
    p.add_argument("--duration", type=float, default=6.0, help="simulated seconds")
    p.add_argument("--out", default="results/examples", help="folder for the figure")
    args = p.parse_args(argv)
    fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for ax, predictor in zip(axes, ("rollout", "none")):
        t, e = run(predictor, args.delay, args.duration)
        ax.plot(t, e)
        ax.set_title(f"D = {args.delay:g} s, predictor: {predictor} "
                     f"(max |e| {np.abs(e).max():.3g} rad)")
        ax.set_ylabel("q_des - q (rad)")
    axes[-1].set_xlabel("t (s)")
    fig.tight_layout()
    out = Path(args.out) / "delayed_arm.png"
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=90)
    print(out)


# %%
# Both loops, D = 0.5 s in the gallery: the predictor's error peaks near t = D, when
# the first computed torque arrives, and converges; without it the loop diverges.

if __name__ == "__main__":
    main()
