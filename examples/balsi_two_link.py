"""BaLSI adaptive control of the seed's two-link arm (Chapter 4, Sec. 4.3)
========================================================================

Builds the closed loop plant -> backstepping controller <- BaLSI identifier, simulates
it, and plots the parameter estimates (with the event times, dotted) and the error
norm. The estimates jump to the true parameters at the first event, after which the
error converges.

Run it as a script (``--case tracking`` for the tracking case)::

    python examples/balsi_two_link.py --duration 10
"""

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from armlab.diagrams.balsi import make_balsi_diagram, make_simulator  # noqa: E402
from armlab.diagrams.balsi_cases import make_case  # noqa: E402


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.partition("\n")[0])
    p.add_argument("--case", default="regulation", choices=("regulation", "tracking"))
    p.add_argument("--duration", type=float, default=10.0, help="simulated seconds")
    p.add_argument("--out", default="results/examples", help="folder for the figure")
    args = p.parse_args(argv)
    case = make_case(args.case, duration=args.duration)
    built = make_balsi_diagram(case, "balsi")
    sim = make_simulator(built, case)
    sim.AdvanceTo(args.duration)
    ctx = sim.get_context()
    theta, state, desired = (built.log(k, ctx) for k in ("theta_hat", "state", "desired"))
    ident = built["identifier"]
    events = ident.events(ident.GetMyContextFromRoot(ctx))
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    a1.plot(theta.sample_times(), theta.data().T)
    for ev in events:
        a1.axvline(ev.time, color="k", lw=0.6, ls=":")
    a1.set_title(f"BaLSI, {args.case}: estimates (true {np.round(built.handles.theta_true, 3)})")
    err = np.linalg.norm(state.data().T - desired.data().T[:, :4], axis=1)
    a2.semilogy(state.sample_times(), np.maximum(err, 1e-12))
    a2.set_ylabel("|E|")
    a2.set_xlabel("t (s)")
    fig.tight_layout()
    out = Path(args.out) / f"balsi_two_link_{args.case}.png"
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=90)
    print(out, "events at", [round(ev.time, 3) for ev in events])


# %%
# Regulation to the upright equilibrium: the estimates (top) and the error norm
# (bottom, log scale).

if __name__ == "__main__":
    main()
