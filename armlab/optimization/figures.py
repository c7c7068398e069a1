"""Figures of Chapter 2's optimization (Agg backend, returned as matplotlib Figures)."""

from __future__ import annotations

import numpy as np

from armlab.optimization.trajectory import JOINT_LABELS


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _grid(plt, title):
    fig, axes = plt.subplots(2, 4, figsize=(14, 6), sharex=True)
    fig.suptitle(title)
    axes = axes.ravel()
    return fig, axes


def _plot_joints(reports: dict, title: str, value, ylabel: str):
    """One panel per joint of ``value(report)`` (N, 7) for several motions."""
    plt = _plt()
    fig, axes = _grid(plt, title)
    for label, rep in reports.items():
        y = value(rep)
        for i in range(7):
            axes[i].plot(rep.t, y[:, i], label=label)
    for i in range(7):
        axes[i].set_title(JOINT_LABELS[i])
        axes[i].set_ylabel(ylabel)
        axes[i].grid(alpha=0.3)
    axes[7].axis("off")
    axes[0].legend(fontsize=8)
    for ax in axes[3:7]:
        ax.set_xlabel("t (s)")
    axes[3].xaxis.set_tick_params(labelbottom=True)  # the panel below it is empty
    fig.set_layout_engine("tight")
    return fig


def plot_torques(reports: dict):
    """Torque per joint (Fig. 2.4-style) for several motions {label: EnergyReport}."""
    return _plot_joints(reports, "Joint torques (2.5) + S1 spring", lambda r: r.tau,
                        "torque (N m)")


def plot_paths(reports: dict, title="Nominal vs optimal joint paths (Fig. 2.12)"):
    """Joint angles (deg) for several motions."""
    return _plot_joints(reports, title, lambda r: np.degrees(r.q), "q (deg)")


def plot_B_history(x, history, bounds=None, title="B convergence", xlabel="iteration"):
    """B_i (normalized, (2.25)) against iterations/generations, one panel per joint."""
    plt = _plt()
    fig, axes = _grid(plt, title)
    history = np.asarray(history)
    for i in range(7):
        axes[i].plot(x, history[:, i])
        if bounds is not None:
            for b in (bounds[0][i], bounds[1][i]):
                axes[i].axhline(b, color="k", lw=0.6, ls=":")
        axes[i].set_title(f"B_n {JOINT_LABELS[i]}")
        axes[i].grid(alpha=0.3)
    for ax in axes[3:7]:
        ax.set_xlabel(xlabel)
    axes[3].xaxis.set_tick_params(labelbottom=True)  # the panel below it is empty
    axes[7].axis("off")
    fig.set_layout_engine("tight")
    return fig


def plot_energy_history(x, series: dict, title="Energy convergence", xlabel="iteration",
                        ylabel="E (J)"):
    """Energy curves (Fig. 2.10-2.11): {label: values}."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(7, 4))
    for label, y in series.items():
        ax.plot(x[: len(y)], y, label=label)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.set_layout_engine("tight")
    return fig


def plot_sensitivity(names, first, first_conf, total=None, total_conf=None,
                     title="Global sensitivity (Figs. 2.5-2.6)", labels=("S1", "ST")):
    """Bars with confidence intervals for each parameter."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(11, 4))
    x = np.arange(len(names))
    w = 0.4 if total is not None else 0.8
    ax.bar(x - (w / 2 if total is not None else 0), first, w, yerr=first_conf, capsize=2,
           label=labels[0])
    if total is not None:
        ax.bar(x + w / 2, total, w, yerr=total_conf, capsize=2, label=labels[1])
    ax.set_xticks(x)
    ax.set_xticklabels(names, rotation=45)
    ax.set_title(title)
    ax.grid(alpha=0.3, axis="y")
    ax.legend()
    fig.set_layout_engine("tight")
    return fig
