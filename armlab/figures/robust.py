"""Figures of the robust-delay evidence (:mod:`armlab.experiments.robust_delay`):
matplotlib, Agg backend, PNG written atomically."""

from __future__ import annotations

import itertools

import numpy as np


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path):
    from armlab.io import atomic_savefig

    return atomic_savefig(fig, path, dpi=120, bbox_inches="tight")


def growth_figure(rows, out):
    """The bare arm's largest growth rate along the path: ``growth_rates.png``."""
    plt = _plt()

    fig, ax = plt.subplots(figsize=(6, 3.5))
    t = [r["t_s"] for r in rows]
    ax.plot(t, [r["growth_1_s"] for r in rows], label="links + S1 spring (the arm)")
    ax.plot(t, [r["growth_links_only_1_s"] for r in rows], "--", label="links only")
    ax.set_xlabel("path time (s)")
    ax.set_ylabel("largest sqrt eig M^-1(-dG/dq) (1/s)")
    ax.set_title("open-loop growth rate of the bare arm along the path")
    ax.grid(alpha=0.3)
    ax.legend()
    return _save(fig, f"{out}/growth_rates.png")


def seed_figure(rows, out):
    """The seed loop's spectral radius and offset along the path: ``seed_fragility.png``."""
    plt = _plt()

    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 3.5))
    for E in sorted({r["model_error"] for r in rows}):
        rr = [r for r in rows if r["model_error"] == E]
        if E == 0.0:  # no bias, no offset: only its radius is shown
            a1.plot([r["t_s"] for r in rr], [r["radius"] for r in rr], marker=".",
                    label="E = 0")
            continue
        a1.plot([r["t_s"] for r in rr], [r["radius"] for r in rr], marker=".",
                label=f"E = {E:+.0%}")
        a2.plot([r["t_s"] for r in rr], [np.nan if r["offset_rad"] is None else r["offset_rad"]
                                         for r in rr], marker=".", label=f"E = {E:+.0%}")
    a1.axhline(1.0, color="k", lw=0.8)
    a1.set_xlabel("path time (s)")
    a1.set_ylabel("spectral radius (stable < 1)")
    a1.set_title("seed predictor loop, D = 1 s, frozen at q_des(t)")
    a2.set_xlabel("path time (s)")
    a2.set_ylabel("max |offset| the bias leaves (rad)")
    a2.set_yscale("log")
    for a in (a1, a2):
        a.grid(alpha=0.3)
        a.legend(fontsize=8)
    return _save(fig, f"{out}/seed_fragility.png")


def box_figure(rows, out, design, name=None, title=None):
    """The (E, F) map of a box, worst max |e| over the other axes: ``box_<design>.png``."""
    plt = _plt()

    E = sorted({r["model_error"] for r in rows})
    F = sorted({r["robot_model_error"] for r in rows})
    worst = np.full((len(F), len(E)), np.nan)
    for r in rows:
        i, j = F.index(r["robot_model_error"]), E.index(r["model_error"])
        # a "poor" point (ran to the end above the ok bound) shows its error
        v = r["max_abs_error_rad"] if r["status"] != "diverged" else np.inf
        worst[i, j] = np.nanmax([worst[i, j], v])
    fig, ax = plt.subplots(figsize=(5.5, 4))
    shown = np.where(np.isfinite(worst), worst, np.nan)
    im = ax.imshow(np.log10(shown), origin="lower", cmap="viridis", aspect="auto")
    for i, j in itertools.product(range(len(F)), range(len(E))):
        txt = "div." if not np.isfinite(worst[i, j]) else f"{worst[i, j]:.3f}"
        ax.text(j, i, txt, ha="center", va="center", color="k", fontsize=7,
                bbox={"facecolor": "w", "alpha": 0.6, "lw": 0, "pad": 1})
    ax.set_xticks(range(len(E)), [f"{e:+.0%}" for e in E])
    ax.set_yticks(range(len(F)), [f"{f:+.0%}" for f in F])
    ax.set_xlabel("remote link-mass error")
    ax.set_ylabel("robot-side model error")
    ax.set_title(title or f"{design}: worst max|e| over D^ and payload (rad)", fontsize=9)
    fig.colorbar(im, ax=ax, label="log10 rad")
    return _save(fig, f"{out}/{name or 'box_' + design}.png")
