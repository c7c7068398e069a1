"""Figures of the shipped sweeps: stability and accuracy maps, GA over seeds."""

from __future__ import annotations

import numpy as np

from armlab.io import atomic_savefig


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _records(store, sweep):
    out = []
    for s in sweep.scenarios:
        rec = store.load(s)
        if rec is not None:
            out.append((s, rec["result"]))
    return out


def stability_map(store, sweep, path, title="Stability over delay and model error"):
    """One panel per predictor: max |e| (log colour; '*': "poor", above the ok bound) or
    'x' (diverged) over (D, mass error)."""
    plt = _plt()
    recs = _records(store, sweep)
    preds = sorted({s.params["predictor"] for s, _ in recs})
    delays = sorted({s.params["delay"] for s, _ in recs})
    errors = sorted({s.params["model_error"] for s, _ in recs})
    fig, axes = plt.subplots(1, len(preds), figsize=(5.5 * len(preds), 4.2), squeeze=False)
    for ax, p in zip(axes[0], preds):
        grid = np.full((len(errors), len(delays)), np.nan)
        div = np.zeros_like(grid, dtype=bool)
        poor = np.zeros_like(div)
        for s, r in recs:
            if s.params["predictor"] != p:
                continue
            i, j = errors.index(s.params["model_error"]), delays.index(s.params["delay"])
            if _scored(r):
                grid[i, j] = np.log10(r["max_abs_error_rad"])
                poor[i, j] = r.get("status") == "poor"
            else:
                div[i, j] = True
        im = ax.imshow(grid, origin="lower", aspect="auto", cmap="viridis", vmin=-3.5, vmax=0)
        for i, j in zip(*np.nonzero(div)):
            ax.text(j, i, "x", ha="center", va="center", color="red", fontsize=12)
        for i, j in zip(*np.nonzero(poor)):
            ax.text(j, i, "*", ha="center", va="center", color="orange", fontsize=12)
        ax.set_xticks(range(len(delays)), [f"{d:g}" for d in delays])
        ax.set_yticks(range(len(errors)), [f"{100 * e:+.0f} %" for e in errors])
        ax.set_xlabel("delay D (s)")
        ax.set_ylabel("model link-mass error")
        ax.set_title(f"predictor: {p}  (x = diverged, * = poor)")
        fig.colorbar(im, ax=ax, label="log10 max |e| over [D+3 s, end] (rad)")
    fig.suptitle(title)
    fig.set_layout_engine("tight")
    return _save(fig, path)


def _scored(r: dict) -> bool:
    """A run with a tail figure to map: it ran to the end ("ok", or "poor": above the ok
    bound, shown with its value and marked), as opposed to "diverged" (an x)."""
    return r.get("status") in ("ok", "poor") and bool(r.get("max_abs_error_rad"))


def accuracy_map(store, sweep, path):
    """Prediction error in q over (D, Ts), one curve per (predictor, Ts)."""
    plt = _plt()
    recs = _records(store, sweep)
    fig, ax = plt.subplots(figsize=(6.5, 4.2))
    keys = sorted({(s.params["predictor"], s.params["period"]) for s, _ in recs})
    for pred, period in keys:
        pts = sorted((s.params["delay"], (r.get("max_prediction_error") or {}).get("q_rad"))
                     for s, r in recs
                     if s.params["predictor"] == pred and s.params["period"] == period)
        xs = [d for d, e in pts if e]
        ys = [e for d, e in pts if e]
        ax.semilogy(xs, ys, "o-" if pred == "rollout" else "s--", label=f"{pred}, Ts = {period:g} s")
    ax.set_xlabel("delay D (s)")
    ax.set_ylabel("max |P(t) - q(t + D)| (rad)")
    ax.set_title("Predictor accuracy over D and Ts (exact model)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.set_layout_engine("tight")
    return _save(fig, path)


def ga_seed_plot(store, sweep, path):
    """GA optimum per seed (one population and islands)."""
    plt = _plt()
    recs = _records(store, sweep)
    fig, ax = plt.subplots(figsize=(6.5, 4.0))
    for islands in sorted({s.params["islands"] for s, _ in recs}):
        pts = sorted((s.seed, r["energy_J"]) for s, r in recs
                     if s.params["islands"] == islands and "energy_J" in r)
        ax.plot([p[0] for p in pts], [p[1] for p in pts], "o-",
                label="islands" if islands else "one population")
    ax.set_xlabel("seed")
    ax.set_ylabel("best energy (J)")
    ax.set_title("GA optimum over seeds")
    ax.legend()
    ax.grid(True, alpha=0.3)
    fig.set_layout_engine("tight")
    return _save(fig, path)


def _save(fig, path):

    atomic_savefig(fig, path, dpi=110)
    return path


def es_tuning_map(store, sweep, path):
    """ES over (kappa, a): gap to the best energy found (log colour) and iterations."""
    plt = _plt()
    recs = [(s, r) for s, r in _records(store, sweep) if "energy_J" in r]
    gains = sorted({s.params["gain"] for s, _ in recs})
    amps = sorted({s.params["amplitude"] for s, _ in recs})
    best = min(r["energy_J"] for _, r in recs)
    gap = np.full((len(amps), len(gains)), np.nan)
    its = np.zeros_like(gap)
    for s, r in recs:
        i, j = amps.index(s.params["amplitude"]), gains.index(s.params["gain"])
        gap[i, j] = np.log10(max(r["energy_J"] - best, 1e-6))
        its[i, j] = r.get("iterations") or 0
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    im = ax.imshow(gap, origin="lower", aspect="auto", cmap="magma_r", vmin=-6, vmax=1)
    for i in range(len(amps)):
        for j in range(len(gains)):
            ax.text(j, i, f"{int(its[i, j])}", ha="center", va="center", fontsize=8,
                    color="w" if gap[i, j] > -2 else "k")
    ax.set_xticks(range(len(gains)), [f"{g:g}" for g in gains])
    ax.set_yticks(range(len(amps)), [f"{a:g}" for a in amps])
    ax.set_xlabel("gain kappa")
    ax.set_ylabel("dither amplitude a (ln B)")
    ax.set_title("ES tuning: log10(E - E_best) in J; numbers: iterations")
    fig.colorbar(im, ax=ax)
    fig.set_layout_engine("tight")
    return _save(fig, path)


#: How each swept parameter of the ``delay`` kind reads on an axis.
AXIS_LABELS = {
    "delay": ("input delay D (s)", lambda v: f"{v:g}"),
    "model_error": ("remote link-mass error", lambda v: f"{100 * v:+.0f} %"),
    "robot_model_error": ("robot-side model error", lambda v: f"{100 * v:+.0f} %"),
    "payload_kg": ("unknown payload (kg)", lambda v: f"{v:g}"),
    "assumed_delay_factor": ("assumed delay D^ / D", lambda v: f"{v:g}"),
    "noise": ("joint-angle noise (rad)", lambda v: f"{v:g}"),
}


def _design_panel(s) -> str:
    a = s.params.get("adaptive", "none")
    return s.params["design"] if a == "none" else f"{s.params['design']} + {a}"


def _design_order(d: str):
    return ["seed", "robust", "impedance"].index(d.split(" ")[0]), d


def design_map(store, sweep, path, x: str, y: str, title: str, panel=None):
    """One panel per design (or per ``panel(scenario)``, a label): max |e| over
    [D + 3 s, end] (log colour, value printed; a '*' marks a "poor" run, above the ok
    bound) or 'x' (diverged) over the swept parameters ``x`` and ``y`` (the robust
    design's maps)."""
    plt = _plt()
    recs = _records(store, sweep)
    # a design's name is short; a panel key's label gets the legend on its own line
    order, named, gap = (_design_order, "design ", "  ") if panel is None else (str, "", "\n")
    panel = panel or _design_panel
    designs = sorted({panel(s) for s, _ in recs}, key=order)
    xs = sorted({s.params[x] for s, _ in recs})
    ys = sorted({s.params[y] for s, _ in recs})
    fig, axes = plt.subplots(1, len(designs), figsize=(4.6 * len(designs), 4.0),
                             squeeze=False)
    im = None
    for k, (ax, d) in enumerate(zip(axes[0], designs)):
        grid = np.full((len(ys), len(xs)), np.nan)
        div = np.zeros_like(grid, dtype=bool)
        poor = np.zeros_like(div)
        for s, r in recs:
            if panel(s) != d:
                continue
            i, j = ys.index(s.params[y]), xs.index(s.params[x])
            if _scored(r):
                grid[i, j] = r["max_abs_error_rad"]
                poor[i, j] = r.get("status") == "poor"
            else:
                div[i, j] = True
        im = ax.imshow(np.log10(grid), origin="lower", aspect="auto", cmap="viridis",
                       vmin=-3.5, vmax=0)
        for i in range(len(ys)):
            for j in range(len(xs)):
                if div[i, j]:
                    ax.text(j, i, "x", ha="center", va="center", color="red", fontsize=12)
                elif np.isfinite(grid[i, j]):
                    ax.text(j, i, f"{grid[i, j]:.3f}" + ("*" if poor[i, j] else ""),
                            ha="center", va="center", fontsize=6,
                            color="w" if grid[i, j] < 0.01 else "k")
        (xl, xf), (yl, yf) = AXIS_LABELS.get(x, (x, str)), AXIS_LABELS.get(y, (y, str))
        ax.set_xticks(range(len(xs)), [xf(v) for v in xs], fontsize=7)
        ax.set_yticks(range(len(ys)), [yf(v) for v in ys], fontsize=7)
        ax.set_xlabel(xl)
        if k == 0:
            ax.set_ylabel(yl)
        ax.set_title(f"{named}{d}{gap}(x = diverged, * = poor: above the ok bound)",
                     fontsize=9)
    if gap == "\n":
        fig.subplots_adjust(top=0.80)  # room for the two-line panel titles
    fig.colorbar(im, ax=list(axes[0]), label="log10 max |e| over [D+3 s, end] (rad)")
    fig.suptitle(title, fontsize=10)
    return _save(fig, path)


def _gain_grid(recs, xs, ys, bound):
    """(tail, whole, peak share) grids of the observer-gain map's panel."""
    tail = np.full((len(ys), len(xs)), np.nan)
    whole, share = tail.copy(), tail.copy()
    for s, r in recs:
        if s.params["observer_bound"] != bound or not _scored(r):
            continue
        i, j = ys.index(s.params["encoder_noise"]), xs.index(s.params["local_observer"])
        tail[i, j] = r["max_abs_error_rad"]
        whole[i, j] = r["max_abs_error_whole_run_rad"]
        share[i, j] = r.get("peak_torque_share", np.nan)
    return tail, whole, share


def observer_gain_map(store, sweep, path, title: str):
    """The robot's observer gain K_I over the encoders' noise, one panel per
    ``observer_bound`` (K_I capped per joint by the noise, or on every joint): colour
    log10 max |e| over the tail; printed: tail, whole run (rad) and the worst joint's
    peak torque as a share of its effort limit ('x': diverged)."""
    plt = _plt()
    recs = _records(store, sweep)
    xs = sorted({s.params["local_observer"] for s, _ in recs})
    ys = sorted({s.params["encoder_noise"] for s, _ in recs})
    bounds = sorted({s.params["observer_bound"] for s, _ in recs}, reverse=True)
    fig, axes = plt.subplots(1, len(bounds), figsize=(5.2 * len(bounds), 4.2), squeeze=False)
    im = None
    for k, (ax, bound) in enumerate(zip(axes[0], bounds)):
        tail, whole, share = _gain_grid(recs, xs, ys, bound)
        im = ax.imshow(np.log10(tail), origin="lower", aspect="auto", cmap="viridis",
                       vmin=-3.5, vmax=0)
        for i in range(len(ys)):
            for j in range(len(xs)):
                text = "x" if not np.isfinite(tail[i, j]) else (
                    f"{tail[i, j]:.3f}\n{whole[i, j]:.3f}\n{100 * share[i, j]:.0f} %")
                ax.text(j, i, text, ha="center", va="center", fontsize=6,
                        color="w" if np.isfinite(tail[i, j]) and tail[i, j] < 0.01 else "k")
        ax.set_xticks(range(len(xs)), [f"{v:g}" for v in xs], fontsize=7)
        ax.set_yticks(range(len(ys)), [f"{v:g}" for v in ys], fontsize=7)
        ax.set_xlabel("observer gain K_I (1/s)")
        if k == 0:
            ax.set_ylabel("encoder noise std (rad)")
        ax.set_title("K_I bounded per joint by the noise" if bound else "K_I on every joint",
                     fontsize=9)
    fig.subplots_adjust(top=0.80)  # room for the two-line title
    fig.colorbar(im, ax=list(axes[0]), label="log10 max |e| over [D+3 s, end] (rad)")
    fig.suptitle(title + "\n(printed: tail, whole run max |e| in rad; peak torque / effort "
                 "limit, worst joint)", fontsize=9)
    return _save(fig, path)
