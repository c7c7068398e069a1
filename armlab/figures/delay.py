"""Figures of the delay study (the seed's Figs. 3.3-3.10 and the delay margin), PNG.

Every figure is written with :func:`armlab.io.atomic_savefig`; matplotlib runs on the
Agg backend (no window).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from armlab.io import atomic_savefig

JOINTS = ("S0", "S1", "E0", "E1", "W0", "W1", "W2")


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


#: Line styles cycled over runs drawn on one axis.
LINE_STYLES = ("-", "--", "-.", ":")


def joint_labels(n: int) -> tuple[str, ...]:
    """Baxter's joint names for 7 joints, q1 ... qn otherwise."""
    return JOINTS if n == 7 else tuple(f"q{i + 1}" for i in range(n))


def _n(runs) -> int:
    return max((r.q_des.shape[1] for _, r, *rest in runs), default=7)


def _grid(plt, title: str, n: int = 7):
    rows = (n + 2) // 2  # one panel per joint and one for the legend
    fig, axes = plt.subplots(rows, 2, figsize=(11, 11 * rows / 4), sharex=True)
    axes = axes.ravel()
    for ax in axes[n + 1:]:
        ax.axis("off")
    axes[n].axis("off")
    fig.suptitle(title)
    return fig, axes


def _diverged_at(run):
    """The time a watch stopped ``run``, or None if it ran to the end."""
    outcome = getattr(run, "outcome", None)
    if outcome is None or getattr(outcome, "status", "ok") != "diverged" or not run.t.size:
        return None
    return float(run.t[-1])


def mark_divergence(ax, t, y, run, label: bool = True) -> None:
    """A cross at the last point of a curve whose run diverged, and its time: a curve
    that stops is a run that was stopped, not a plot cut short."""
    at = _diverged_at(run)
    if at is None or not len(t):
        return
    ok = np.isfinite(y)
    if not ok.any():
        return
    k = int(np.flatnonzero(ok)[-1])
    ax.plot([t[k]], [y[k]], "x", color="tab:red", ms=8, mew=2,
            label=f"diverged at {at:.2f} s" if label else None)


def _finish(fig, axes, path: Path, ylabel: str, n: int = 7):

    for i, ax in enumerate(axes[:n]):
        ax.set_title(joint_labels(n)[i], loc="left", fontsize=10)
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.3)
        if i + 2 >= n:  # no joint panel below: this one carries the time axis
            ax.xaxis.set_tick_params(labelbottom=True)
            ax.set_xlabel("t (s)")
    handles, labels = axes[0].get_legend_handles_labels()
    if handles:
        axes[n].legend(handles, labels, loc="center", frameon=False)
    fig.set_layout_engine("tight")
    atomic_savefig(fig, path, dpi=90)
    return path


def _joint_curves(runs, title: str, n: int, series, draw):
    """One panel per joint and a curve per run: ``series(run)`` gives its (t, Y) and
    ``draw(ax, t, y, label)`` draws one joint's column; a diverged run's end is marked."""
    plt = _plt()
    fig, axes = _grid(plt, title, n)
    for label, r in runs:
        t, Y = series(r)
        for i in range(n):
            draw(axes[i], t, Y[:, i], label)
            mark_divergence(axes[i], t, Y[:, i], r, label=i == 0)
    return fig, axes


def joint_paths(runs, path: Path, title: str) -> Path:
    """q(t) of each run and q_des(t) (cf. Figs. 3.3, 3.5). ``runs``: [(label, DelayRun)]."""
    n = _n(runs)
    fig, axes = _joint_curves(runs, title, n, lambda r: (r.t, r.x),
                              lambda ax, t, y, label: ax.plot(t, y, lw=1.2, label=label))
    if runs:
        r = max((r for _, r in runs), key=lambda r: r.t.size)
        for i in range(n):
            axes[i].plot(r.t, r.q_des[:, i], "k--", lw=1.0, label="q_des" if i == 0 else None)
    return _finish(fig, axes, path, "q (rad)", n)


def torques(runs, path: Path, title: str) -> Path:
    """Applied torque of each run (cf. Figs. 3.4, 3.6), as held (steps)."""
    n = _n(runs)
    fig, axes = _joint_curves(
        runs, title, n, lambda r: (r.t_hold, r.applied),
        lambda ax, t, y, label: ax.step(t, y, where="post", lw=1.0, label=label))
    return _finish(fig, axes, path, "torque (N m)", n)


def _save_stacked(fig, axes, title: str, path: Path) -> Path:
    """Grid on every panel, the title, and the PNG written."""
    for a in axes:
        a.grid(True, alpha=0.3)
    fig.suptitle(title)
    fig.set_layout_engine("tight")
    atomic_savefig(fig, path, dpi=90)
    return path


def tracking_errors(run, path: Path, title: str) -> Path:
    """e1 = q_des - q of every joint in one run (cf. Figs. 3.7-3.10)."""

    plt = _plt()
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(9, 7), sharex=True)
    n = run.q_des.shape[1]
    e = run.q_des - run.x[:, :n]
    for i in range(n):
        a1.plot(run.t, e[:, i], lw=1.1, label=joint_labels(n)[i])
        a2.semilogy(run.t, np.maximum(np.abs(e[:, i]), 1e-8), lw=1.0)
        mark_divergence(a1, run.t, e[:, i], run, label=i == 0)
    a1.set_ylabel("e1 (rad)")
    a2.set_ylabel("|e1| (rad)")
    a2.set_xlabel("t (s)")
    a1.legend(ncol=n, fontsize=8, loc="upper right")
    return _save_stacked(fig, (a1, a2), title, path)


def prediction_errors(runs, path: Path, title: str) -> Path:
    """max over joints of |P(t_k) - X(t_k + D)| against t_k + D. ``runs``:
    [(label, DelayRun, D)]."""

    plt = _plt()
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(9, 6.5), sharex=True)
    # curves that coincide stay visible: each run its own line style over the colours
    for j, (label, r, delay) in enumerate(runs):
        ls = LINE_STYLES[j % len(LINE_STYLES)]
        N = int(round(delay / np.median(np.diff(r.t)))) if r.t.size > 1 else 0
        k = np.arange(r.prediction.shape[0])
        k = k[k + N < r.x.shape[0]]
        if not k.size:
            continue
        d = r.prediction[k] - r.x[k + N]
        n = r.q_des.shape[1]
        eq = np.maximum(np.abs(d[:, :n]).max(axis=1), 1e-12)
        ev = np.maximum(np.abs(d[:, n:]).max(axis=1), 1e-12)
        a1.semilogy(r.t[k + N], eq, lw=1.0, ls=ls, label=label)
        a2.semilogy(r.t[k + N], ev, lw=1.0, ls=ls)
        mark_divergence(a1, r.t[k + N], eq, r)
        mark_divergence(a2, r.t[k + N], ev, r, label=False)
    a1.set_ylabel("max |P_q - q| (rad)")
    a2.set_ylabel("max |P_v - qd| (rad/s)")
    a2.set_xlabel("t_k + D (s)")
    a1.legend(fontsize=8)
    return _save_stacked(fig, (a1, a2), title, path)


def delay_margin_plot(sweep, margin: dict, radius_curve, path: Path) -> Path:
    """Uncompensated sweep against the linearized prediction.

    Args:
        sweep: rows with ``delay_s``, ``status``, ``max_abs_error_whole_run_rad``,
            ``diverged_at_s``.
        margin: :func:`delay_margin_report` of the gains.
        radius_curve: (delays, spectral radius of the worst mode) of the sampled model.
    """

    plt = _plt()
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(9, 7), sharex=True)
    d = np.array([r["delay_s"] for r in sweep])
    ok = np.array([r["status"] != "diverged" for r in sweep])  # "poor" runs are stable
    err = np.array([r["max_abs_error_whole_run_rad"] or np.nan for r in sweep])
    a1.semilogy(d[ok], err[ok], "o-", color="tab:blue", label="stable run: max |e| (whole run)")
    if (~ok).any():
        a1.semilogy(d[~ok], np.full((~ok).sum(), max(np.nanmax(err), 1.0)), "x", color="tab:red",
                    ms=9, label="diverged (stopped by a watch)")
    for a in (a1, a2):
        a.axvline(margin["continuous_margin_s"], color="tab:green", ls="--",
                  label=f"continuous-time margin {margin['continuous_margin_s']:.3f} s")
        a.axvline(margin["first_unstable_delay_s"], color="tab:orange", ls=":",
                  label=f"sampled model: first unstable {margin['first_unstable_delay_s']:.2f} s")
        a.grid(True, alpha=0.3)
    a1.set_ylabel("max |q_des - q| (rad)")
    a1.legend(fontsize=8)
    dd, rho = radius_curve
    a2.plot(dd, rho, color="k", lw=1.2, label="spectral radius, worst path mode (linearized)")
    a2.axhline(1.0, color="tab:red", lw=0.8)
    a2.set_ylabel("spectral radius")
    a2.set_xlabel("input delay D (s), no predictor")
    a2.legend(fontsize=8)
    fig.suptitle(f"Delay margin of kappa (3.72), alpha = {margin['alpha']:g}, "
                 f"beta = {margin['beta']:g} 1/s, Ts = {margin['ts_s']:g} s")
    fig.set_layout_engine("tight")
    atomic_savefig(fig, path, dpi=90)
    return path
