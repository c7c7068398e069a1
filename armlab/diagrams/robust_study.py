"""The evidence of issue 11: why the seed breaks, what the robust design holds.

``python -m armlab.diagrams.robust_study PART [--out DIR] [--fast]`` prints one table
per part (JSON lines) and writes its figure:

* ``growth``: eigenvalues of M^-1 (-dG/dq) along the path (the bare arm's unstable
  poles, the issue's 1.4 / 3.5 1/s claim), ``growth_rates.png``.
* ``seed``: the seed's linearized sampled loop (spectral radius, the offset its bias
  leaves) along the path for several mass errors, and the same runs simulated;
  ``seed_fragility.png``.
* ``check``: linear analysis against simulation at rest: a 0.02 rad step at a path
  configuration, the error envelope per second in both, for several designs and
  mismatches (:func:`static_check`).
* ``box``: the issue's box (remote mass error x robot-side error x D^ x payload, with
  noise, friction and saturation switchable) for a design; ``box_<design>.png``
  (:mod:`armlab.diagrams.robust_box` runs the full grid with interior points).
* ``claims``: the issue's prototype claims, each re-run here (:func:`claims_table`).
* ``tolerance``: the largest E, F, |D^ - D| each design's linear loop tolerates at five
  path points (:func:`tolerance_table`; ~30 min on the shared machine).
"""

from __future__ import annotations

import argparse
import itertools
import json
import math

import numpy as np

from armlab.controllers.predictor_analysis import (
    LoopSpec,
    gravity_growth_rates,
    linearize,
    loop_affine,
    spectral_radius,
    steady_offset,
)
from armlab.diagrams.pick_place_path import DesiredSample, PickPlacePath
from armlab.diagrams.robust_delay import RobustDelayConfig
from armlab.diagrams.robust_run import run_robust_case
from armlab.models.dynamics import ArmDynamics


def growth_table(times) -> list[dict]:
    """Largest sqrt(eig M^-1 (-dG/dq)) (1/s) along the path, with and without spring."""
    dyn, path = ArmDynamics("right"), PickPlacePath()
    rows = []
    for t in times:
        lin = linearize(dyn, path.q(t))
        links = replace_K(lin, lin.K_links)
        rows.append({"t_s": float(t), "growth_1_s": float(gravity_growth_rates(lin).max()),
                     "growth_links_only_1_s": float(gravity_growth_rates(links).max())})
    g = np.array([r["growth_1_s"] for r in rows])
    summary = {"median_1_s": float(np.median(g)), "worst_1_s": float(g.max()),
               "worst_t_s": float(times[int(g.argmax())]),
               "amplification_over_1_s": float(math.cosh(g.max()))}
    return rows, summary


def replace_K(lin, K):
    from dataclasses import replace

    return replace(lin, K=K)


def seed_table(times, errors, delay_steps: int = 100) -> list[dict]:
    """Spectral radius and steady offset of the seed's loop along the path."""
    dyn, path = ArmDynamics("right"), PickPlacePath()
    lins = [linearize(dyn, path.q(t)) for t in times]
    rows = []
    for E in errors:
        spec = LoopSpec(delay_steps=delay_steps, model_error=E)
        for t, lin in zip(times, lins):
            rho = spectral_radius(lin, spec)
            off = float(np.abs(steady_offset(lin, spec)).max()) if rho < 1 else None
            rows.append({"model_error": E, "t_s": float(t), "radius": rho,
                         "offset_rad": off})
    return rows


class StepPath:
    """q_des = q* for all t, starting from q* + step (a step response at rest)."""

    def __init__(self, q, step: float, duration: float):
        self._q = np.asarray(q, float)
        self.start = self._q + step
        self.end = self._q
        self.duration = float(duration)

    def q(self, t):
        return self._q.copy()

    def sample(self, t):
        z = np.zeros(self._q.size)
        return DesiredSample(self._q.copy(), z, z.copy())

    def sample_many(self, times):
        k = len(times)
        return np.tile(self._q, (k, 1)), np.zeros((k, 7)), np.zeros((k, 7))


def spec_of(cfg: RobustDelayConfig, built) -> LoopSpec:
    """The LoopSpec of a resolved diagram configuration."""
    shaped = cfg.local_damping_shape == "inertia"
    return LoopSpec(
        delay_steps=built.config["delay_steps"],
        assumed_steps=built.config["assumed_delay_steps"],
        output_steps=built.config["output_delay_steps"], model_error=cfg.model_error,
        robot_model_error=cfg.robot_model_error, local_gravity=bool(cfg.local_gravity),
        damping_rate=float(cfg.local_damping) if shaped else 0.0,
        local_damping=None if shaped else built.handles["local_damping_Nms"],
        local_observer=float(cfg.local_observer or 0.0),
        correction="observer" if cfg.correction == "observer" else "none",
        alpha=cfg.alpha, beta=cfg.beta, observer_rate=cfg.observer_rate,
        disturbance_rate=cfg.disturbance_rate, disturbance_order=cfg.disturbance_order,
        held_damping=cfg.correction != "seed")


def static_check(t_path: float, cfg: RobustDelayConfig, step: float = 0.02,
                 duration: float = 8.0) -> dict:
    """A step of ``step`` rad on every joint at rest at q_des(t_path): the simulated
    error envelope per second against the linear map z+ = F z + g iterated from the
    same start, and the spectral radius."""
    cfg = cfg.resolved()
    q = PickPlacePath().q(t_path)
    res, run, built = run_robust_case(cfg, duration=duration,
                                      path=StepPath(q, step, duration))
    e = np.abs(run.q_des - run.x[:, :7]).max(axis=1)
    sim = [float(e[(run.t >= s) & (run.t < s + 1)].max()) for s in range(int(run.t[-1]))]
    lin = linearize(ArmDynamics("right"), q, cfg.payload_kg)
    spec = spec_of(cfg, built)
    F, g = loop_affine(lin, spec)
    # start at the loop's fixed point (torques in flight = the holding ones), then the
    # step, as the simulation starts at rest with the line full of the holding torque
    z = np.linalg.solve(np.eye(F.shape[0]) - F, g)
    n = q.size
    z[:n] += step
    # ... the line full of the holding torque *at the offset* (what the plant needs there
    # beyond the local loop's compensation)
    K_loc = ((1 + spec.robot_model_error) * lin.K_links + lin.K_spring) \
        if spec.local_gravity else 0.0
    du = (lin.K - K_loc) @ np.full(n, step)
    npl = 3 * n if spec.local_observer > 0 else 2 * n
    off = npl + 2 * n * spec.output_steps
    Nh = spec.delay_steps if spec.assumed_steps is None else spec.assumed_steps
    for j in range(max(spec.delay_steps, Nh + spec.output_steps) + 1):
        z[off + n * j:off + n * (j + 1)] += du
    if spec.correction == "observer":  # the observer starts at the measured rest state
        z[F.shape[0] - 4 * n:F.shape[0] - 3 * n] += step
    el = []
    for _ in range(int(round(duration / cfg.period))):
        z = F @ z + g
        el.append(np.abs(z[:n]).max())
    el = np.array(el)
    per = int(round(1.0 / cfg.period))
    linear = [float(el[s * per:(s + 1) * per].max()) for s in range(int(duration))]
    return {"t_path_s": t_path, "status": res["status"], "diverged_at_s": res["diverged_at_s"],
            "sim_envelope_rad": sim, "linear_envelope_rad": linear,
            "radius": spectral_radius(lin, spec)}


BOX_E = (-0.2, -0.1, 0.0, 0.1, 0.2)
BOX_F = (-0.1, -0.05, 0.0, 0.05, 0.1)


def box_table(design: str = "robust", E=BOX_E, F=BOX_F, assumed=(0.9, 1.0, 1.1),
              payloads=(0.0,), noise: float = 1e-3, friction=(0.5, 0.3),
              saturate: bool = True, **overrides) -> list[dict]:
    """max |e| over [D + 3 s, end] (or the divergence time) over the box."""
    rows = []
    for e, f, dh, m in itertools.product(E, F, assumed, payloads):
        cfg = RobustDelayConfig(design=design, model_error=e, robot_model_error=f,
                                assumed_delay=dh, payload_kg=m, noise=noise,
                                friction=tuple(friction), saturate=saturate, **overrides)
        r, run, built = run_robust_case(cfg)
        rows.append({"design": design, "model_error": e, "robot_model_error": f,
                     "assumed_delay_s": dh, "payload_kg": m, "noise_rad": noise,
                     "friction": list(friction), "saturate": saturate,
                     "status": r["status"], "diverged_at_s": r["diverged_at_s"],
                     "max_abs_error_rad": r["max_abs_error_rad"],
                     "max_abs_error_per_joint_rad": r["max_abs_error_per_joint_rad"],
                     "wall_s": r["wall_s"]})
    return rows


#: The issue's prototype designs, as switches of RobustDelayConfig (no observers).
LOCAL_ONLY = dict(design="robust", local_damping=0.0, local_observer=0.0, correction="none",
                  substeps=1)
LOCAL_DAMPED = dict(LOCAL_ONLY, local_damping=10.0)


def uniform_damping_rollout(b: float = 1.0, delay: float = 1.0, period: float = 0.01) -> float:
    """max |P| of the seed's roll-out (heun2, one step per two periods) of the gravity-
    compensated arm with a uniform joint damping b, from rest under zero torque plus a
    small kick: the explicit scheme meets W2's b / I (~3e3 1/s) with a 20 ms step."""
    from armlab.controllers.local_loop import local_loop_model
    from armlab.controllers.predictor import make_predictor

    dyn = local_loop_model(ArmDynamics("right"), np.full(7, float(b)))
    pred = make_predictor("rollout", dyn, period, int(round(delay / period)))
    x0 = np.concatenate([PickPlacePath().start, np.full(7, 0.01)])
    return float(np.abs(pred.predict(x0, np.zeros((pred.steps, 7)))).max())


def claims_table() -> list[dict]:
    """Each claim of the issue's prototype, re-run (max |e| over [D + 3 s, end] or the
    divergence time), D = 1 s, no friction, no noise."""
    cases = [
        ("seed, E = +2 %", dict(design="seed", model_error=0.02)),
        ("seed, 1 kg payload", dict(design="seed", payload_kg=1.0)),
        ("local gravity comp (exact robot model), E = +20 %", dict(LOCAL_ONLY, model_error=0.2)),
        ("local gravity comp (exact robot model), E = -20 %",
         dict(LOCAL_ONLY, model_error=-0.2)),
        ("+ local damping 10 1/s, E = +20 %", dict(LOCAL_DAMPED, model_error=0.2)),
        ("+ local damping 10 1/s, E = -20 %", dict(LOCAL_DAMPED, model_error=-0.2)),
        ("local gravity comp, robot model as wrong as remote, E = F = +10 %",
         dict(LOCAL_ONLY, model_error=0.1, robot_model_error=0.1)),
        ("local gravity comp, robot model as wrong as remote, E = F = -10 %",
         dict(LOCAL_ONLY, model_error=-0.1, robot_model_error=-0.1)),
        ("local gravity comp + damping, 1 kg payload unknown to both",
         dict(LOCAL_DAMPED, payload_kg=1.0)),
        ("robust, 1 kg payload", dict(payload_kg=1.0)),
    ]
    rows = []
    for name, kw in cases:
        r, _, _ = run_robust_case(RobustDelayConfig(**kw))
        rows.append({"case": name, "status": r["status"], "diverged_at_s": r["diverged_at_s"],
                     "max_abs_error_rad": r["max_abs_error_rad"]})
    rows.append({"case": "roll-out with uniform damping 1 N m s/rad: max |P| after 1 s",
                 "value": uniform_damping_rollout(1.0)})
    return rows


def tolerance_table(times=(0.0, 1.5, 3.0, 4.5, 6.0)) -> list[dict]:
    """Per design: the largest remote (E) and robot-side (F) mass errors, each sign,
    and the largest delay mismatch (periods, to 0.3 s) with a stable linear loop at
    every configuration q_des(t)."""
    from armlab.controllers.predictor_analysis import tolerated_error
    from armlab.diagrams.robust_delay import make_robust_delay_diagram

    dyn, path = ArmDynamics("right"), PickPlacePath()
    lins = [linearize(dyn, path.q(t)) for t in times]
    rows = []
    for name, kw in (("seed", dict(design="seed")), ("local gravity only", LOCAL_ONLY),
                     ("local gravity + damping 10", LOCAL_DAMPED), ("robust", {})):
        cfg = RobustDelayConfig(**kw).resolved()
        spec = spec_of(cfg, make_robust_delay_diagram(cfg))
        row = {"design": name}
        for fld in ("model_error", "robot_model_error"):
            for sg, tag in ((1, "+"), (-1, "-")):
                row[fld + tag] = tolerated_error(lins, spec, fld, sg, limit=0.5, tol=0.005)
        for sg, tag in ((1, "+"), (-1, "-")):
            ok = 0
            for dn in range(1, 31):
                s = spec.with_(assumed_steps=spec.delay_steps + sg * dn)
                if not all(spectral_radius(lin, s) < 1 for lin in lins):
                    break
                ok = dn
            row["assumed_delay" + tag + "_s"] = ok * cfg.period
        rows.append(row)
    return rows


def _figure_growth(rows, out):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from armlab.io import atomic_savefig

    fig, ax = plt.subplots(figsize=(6, 3.5))
    t = [r["t_s"] for r in rows]
    ax.plot(t, [r["growth_1_s"] for r in rows], label="links + S1 spring (the arm)")
    ax.plot(t, [r["growth_links_only_1_s"] for r in rows], "--", label="links only")
    ax.set_xlabel("path time (s)")
    ax.set_ylabel("largest sqrt eig M^-1(-dG/dq) (1/s)")
    ax.set_title("open-loop growth rate of the bare arm along the path")
    ax.grid(alpha=0.3)
    ax.legend()
    atomic_savefig(fig, f"{out}/growth_rates.png", dpi=120, bbox_inches="tight")


def _figure_seed(rows, out):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from armlab.io import atomic_savefig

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
    atomic_savefig(fig, f"{out}/seed_fragility.png", dpi=120, bbox_inches="tight")


def _figure_box(rows, out, design, name=None, title=None):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from armlab.io import atomic_savefig

    E = sorted({r["model_error"] for r in rows})
    F = sorted({r["robot_model_error"] for r in rows})
    worst = np.full((len(F), len(E)), np.nan)
    for r in rows:
        i, j = F.index(r["robot_model_error"]), E.index(r["model_error"])
        v = r["max_abs_error_rad"] if r["status"] == "ok" else np.inf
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
    atomic_savefig(fig, f"{out}/{name or 'box_' + design}.png", dpi=120, bbox_inches="tight")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("part", choices=("growth", "seed", "check", "box", "claims", "tolerance"))
    ap.add_argument("--out", default=".")
    ap.add_argument("--design", default="robust")
    ap.add_argument("--payloads", default="0")
    ap.add_argument("--no-friction", action="store_true")
    ap.add_argument("--fast", action="store_true", help="corners only (box), fewer points")
    args = ap.parse_args(argv)
    if args.part == "growth":
        rows, summary = growth_table(np.linspace(0, 6, 61))
        print(json.dumps(summary))
        _figure_growth(rows, args.out)
    elif args.part == "seed":
        times = np.linspace(0, 6, 13 if args.fast else 25)
        rows = seed_table(times, (0.0, 0.01, 0.02, -0.02))
        for r in rows:
            print(json.dumps(r))
        _figure_seed(rows, args.out)
    elif args.part == "tolerance":
        for r in tolerance_table():
            print(json.dumps(r))
    elif args.part == "claims":
        for r in claims_table():
            print(json.dumps(r))
    elif args.part == "check":
        cases = [("seed", {}), ("seed", {"model_error": 0.01}),
                 ("robust", {}), ("robust", {"model_error": 0.2}),
                 ("robust", {"robot_model_error": 0.1}), ("robust", {"assumed_delay": 0.9}),
                 ("robust", {"local_damping_shape": "inertia", "local_damping": 30.0,
                             "assumed_delay": 0.9})]
        for design, kw in cases:
            r = static_check(3.0, RobustDelayConfig(design=design, **kw))
            print(json.dumps({"design": design, **kw, **r}))
    else:
        payloads = tuple(float(x) for x in args.payloads.split(","))
        kw = {} if not args.fast else {"E": (-0.2, 0.2), "F": (-0.1, 0.1),
                                        "assumed": (0.9, 1.1)}
        rows = box_table(args.design, payloads=payloads,
                         friction=(0.0, 0.0) if args.no_friction else (0.5, 0.3), **kw)
        for r in rows:
            print(json.dumps(r))
        _figure_box(rows, args.out, args.design)


if __name__ == "__main__":
    main()
