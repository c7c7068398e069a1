"""Figures of Sec. 4.3-4.4 (PNG, Agg backend), from :class:`armlab.experiments.balsi_run.BalsiRun` s.

Seed figure numbers: errors and rates 4.2/4.6 (regulation, without/with identifier),
4.13/4.18 (tracking); torques 4.3/4.7, 4.14/4.19; estimates 4.4, 4.15; joint angles and
rates 4.5, 4.11/4.12 and 4.16/4.17; phase portraits 4.8/4.9, 4.20/4.21; Lyapunov
function 4.10, 4.22.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from armlab.io import atomic_savefig  # noqa: E402

SEED_FIGURES = {
    ("regulation", "none"): {"errors": "4.2", "torques": "4.3"},
    ("regulation", "balsi"): {"errors": "4.6", "torques": "4.7", "estimates": "4.4",
                              "joints": "4.5"},
    ("tracking", "none"): {"errors": "4.13", "torques": "4.14", "joints": "4.11, 4.12"},
    ("tracking", "balsi"): {"errors": "4.18", "torques": "4.19", "estimates": "4.15",
                            "joints": "4.16, 4.17"},
}
PHASE_FIGURES = {"regulation": ("4.8", "4.9"), "tracking": ("4.20", "4.21")}
LYAPUNOV_FIGURE = {"regulation": "4.10", "tracking": "4.22"}
STYLE = {"balsi": dict(color="tab:blue", ls="-"), "none": dict(color="tab:red", ls="--"),
         "slotine-li": dict(color="tab:green", ls=":")}
LABEL = {"balsi": "BaLSI", "none": "no identifier", "slotine-li": "Slotine-Li"}
PARAM_LABELS = ("$a_1$", "$a_2$", "$a_3$", "$a_4$")


def _title(case: str, ident: str, kind: str, text: str) -> str:
    seed = SEED_FIGURES.get((case, ident), {}).get(kind)
    return f"{text} ({case}, {LABEL[ident]})" + (f" - cf. seed Fig. {seed}" if seed else "")


def _events(ax, run) -> None:
    """The identifier's events (4.8)-(4.10) as vertical lines, named once in the legend."""
    for k, ev in enumerate(run.events):
        ax.axvline(ev.time, color="0.6", lw=0.8, ls="-.",
                   label="identifier event" if k == 0 else None)


def _save(fig, path: Path) -> Path:
    fig.set_layout_engine("tight")
    atomic_savefig(fig, path, dpi=110)
    return path


def run_figures(run, out: Path, stem: str) -> list[Path]:
    """The per-run figures of one case and identifier; returns the files written."""
    s = run.summary
    case, ident = s["case"], s["identifier"]
    files = [_errors_figure(run, case, ident, out / f"{stem}_errors.png"),
             _torques_figure(run, case, ident, out / f"{stem}_torques.png"),
             _joints_figure(run, case, ident, out / f"{stem}_joints.png")]
    if ident != "none":
        files.append(_estimates_figure(run, case, ident, out / f"{stem}_estimates.png"))
    return files


def _angle_rate_panels(axes, run, title: str, path: Path, **legend) -> Path:
    """Finish a two-panel angle/rate figure: events, grid, legend, title; write it."""
    for ax in axes:
        _events(ax, run)
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", **legend)
    axes[0].set_title(title, fontsize=9)
    return _save(axes[0].figure, path)


def _errors_figure(run, case: str, ident: str, path: Path) -> Path:
    t, E = run.t, run.state - run.desired[:, :4]
    fig, axes = plt.subplots(2, 1, figsize=(7, 5.5), sharex=True)
    for k in range(2):
        axes[0].plot(t, E[:, k], label=f"joint {k + 1}")
        axes[1].plot(t, E[:, 2 + k], label=f"joint {k + 1}")
    axes[0].set_ylabel("(a) $e_1 = q - q_{des}$ (rad)")
    axes[1].set_ylabel("(b) $e_2 = \\dot q - \\dot q_{des}$ (rad/s)")
    axes[1].set_xlabel("t (s)")
    return _angle_rate_panels(axes, run, _title(case, ident, "errors",
                                                "Tracking errors and rates"), path)


def _torques_figure(run, case: str, ident: str, path: Path) -> Path:
    fig, ax = plt.subplots(figsize=(7, 3.5))
    for k in range(2):
        ax.plot(run.t, run.torque[:, k], label=f"$\\tau_{k + 1}$")
    _events(ax, run)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("torque (N m)")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper right")
    ax.set_title(_title(case, ident, "torques", "Joint torques"), fontsize=9)
    return _save(fig, path)


def _joints_figure(run, case: str, ident: str, path: Path) -> Path:
    t = run.t
    fig, axes = plt.subplots(2, 1, figsize=(7, 5.5), sharex=True)
    for k in range(2):
        line, = axes[0].plot(t, run.state[:, k], label=f"$q_{k + 1}$")
        axes[0].plot(t, run.desired[:, k], color=line.get_color(), ls="--", lw=0.9,
                     label=f"$q_{{{k + 1},des}}$")
        line, = axes[1].plot(t, run.state[:, 2 + k], label=f"$\\dot q_{k + 1}$")
        axes[1].plot(t, run.desired[:, 2 + k], color=line.get_color(), ls="--", lw=0.9,
                     label=f"$\\dot q_{{{k + 1},des}}$")
    axes[0].set_ylabel("angle (rad)")
    axes[1].set_ylabel("rate (rad/s)")
    axes[1].set_xlabel("t (s)")
    return _angle_rate_panels(axes, run, _title(case, ident, "joints",
                                                "Joint angles and rates"), path,
                              fontsize=8, ncol=2)


def _estimates_figure(run, case: str, ident: str, path: Path) -> Path:
    fig, ax = plt.subplots(figsize=(7, 4))
    for k in range(run.theta_hat.shape[1]):
        line, = ax.plot(run.t, run.theta_hat[:, k], label=f"$\\hat{{a}}_{k + 1}$",
                        drawstyle="steps-post" if ident == "balsi" else "default")
        ax.axhline(run.summary["theta_true"][k], color=line.get_color(), ls="--", lw=0.9)
    _events(ax, run)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("estimate (kg m$^2$)")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="center right", fontsize=8, ncol=2)
    ax.set_title(_title(case, ident, "estimates", "Parameter estimates (dashed: true)"),
                 fontsize=9)
    return _save(fig, path)


def comparison_figures(runs: dict, out: Path, stem: str) -> list[Path]:
    """Phase portraits and Lyapunov function of several identifiers on one case."""
    case = next(iter(runs.values())).summary["case"]
    files = []
    for k in range(2):
        fig, ax = plt.subplots(figsize=(5.5, 5))
        for ident, run in runs.items():
            E = run.state - run.desired[:, :4]
            ax.plot(E[:, k], E[:, 2 + k], lw=1.0, label=LABEL[ident], **STYLE[ident])
        ax.plot([0], [0], "k+", ms=10)
        ax.set_xlabel(f"$e_{{1,{k + 1}}}$ (joint {k + 1} angle error, rad)")
        ax.set_ylabel(f"$\\dot e_{{1,{k + 1}}}$ (rad/s)")
        ax.grid(True, alpha=0.3)
        ax.legend()
        ax.set_title(f"Phase portrait, joint {k + 1} ({case}) - cf. seed Fig. "
                     f"{PHASE_FIGURES[case][k]}", fontsize=9)
        files.append(_save(fig, out / f"{stem}_phase_joint{k + 1}.png"))
    fig, ax = plt.subplots(figsize=(7, 4))
    for ident, run in runs.items():
        ax.semilogy(run.t, run.V, label=LABEL[ident], **STYLE[ident])
        if ident == "balsi":
            for ev in run.events:
                ax.plot(ev.time, ev.V, "o", color="tab:blue", ms=4)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("V(x(t)) of the trigger")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    ax.set_title(f"Lyapunov function of the trigger ({case}; dots: events) - cf. seed Fig. "
                 f"{LYAPUNOV_FIGURE[case]}", fontsize=9)
    files.append(_save(fig, out / f"{stem}_lyapunov.png"))
    return files
