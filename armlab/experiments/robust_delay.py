"""The robust design's evidence as experiments: what the robust design holds, and why the
seed's breaks (``armlab delay robust PART``; figures in
:mod:`armlab.figures.robust`).

* :func:`box_points`, :func:`run_box_point`, :func:`summarize_box`: the robust box
  (remote mass error E x robot-side error F x D^ x payload, with noise, friction and
  saturation), grid corners/edges/centre plus seeded interior points.
* :func:`claims_table`: the prototype's claims, each re-run.
* :func:`static_check`: the linear analysis of
  :mod:`armlab.controllers.predictor_analysis` against simulation, a step at rest.
* :func:`growth_table`, :func:`seed_table`, :func:`tolerance_table`: the linear
  analysis along the path (the bare arm's unstable poles, the seed loop's spectral
  radius, each design's tolerated mismatch).

Every run goes through :func:`armlab.experiments.delay_run.run_delay`, so a box point
is exactly ``armlab delay run --design ...`` with the same flags.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import replace

import numpy as np

from armlab.controllers.predictor_analysis import (
    LoopSpec,
    loop_affine,
    spectral_radius,
    steady_offset,
    tolerated_error,
)
from armlab.controllers.rest_linearization import gravity_growth_rates, linearize
from armlab.diagrams.delay import make_delay_diagram
from armlab.diagrams.delay_config import DelayConfig
from armlab.paths.pick_place import PickPlacePath
from armlab.paths.step import StepPath
from armlab.experiments.delay_run import DelayRunConfig, run_delay
from armlab.models.dynamics import ArmDynamics

#: The robust box at D = 1 s: remote link-mass error, robot-side model error, D^ / D,
#: payload (kg). The grid takes these values; interior points are drawn inside.
GRID_E = (-0.2, -0.1, 0.0, 0.1, 0.2)
GRID_F = (-0.1, 0.0, 0.1)
GRID_DH = (0.9, 1.0, 1.1)
GRID_M = (0.0, 1.0)
#: The realism of the box runs: joint noise, friction (viscous, Coulomb), saturation.
BOX_NOISE_RAD = 1e-3
BOX_FRICTION = (0.5, 0.3)
#: The box's bounds on max |e| over [D + 3 s, end]: without and with payload.
BOUND_NO_PAYLOAD_RAD = 0.05
BOUND_PAYLOAD_RAD = 0.1


def box_points(interior: int = 0, seed: int = 0, payloads=GRID_M, delay: float = 1.0,
               period: float = 0.01) -> list[tuple]:
    """(E, F, D^ s, payload kg): the grid, then ``interior`` points drawn uniformly in
    the box (seeded; D^ rounded to whole periods, as the controller needs)."""
    pts = [(e, f, round(dh * delay / period) * period, m)
           for e, f, dh, m in itertools.product(GRID_E, GRID_F, GRID_DH, payloads)]
    rng = np.random.default_rng(seed)
    for _ in range(interior):
        e, f = float(rng.uniform(-0.2, 0.2)), float(rng.uniform(-0.1, 0.1))
        dh = round(float(rng.uniform(0.9, 1.1)) * delay / period) * period
        pts.append((e, f, dh, float(rng.uniform(min(payloads), max(payloads)))))
    return pts


def run_box_point(design: str, E: float, F: float, assumed: float, payload: float, *,
                  delay: float = 1.0, noise: float = BOX_NOISE_RAD,
                  friction=BOX_FRICTION, saturate: bool = True, seed: int = 0,
                  **overrides) -> dict:
    """One box point, scored: max |e| over all joints and over S0 ... W1, over the tail
    [D + 3 s, end] and the whole run after the first torque arrival [D, end]."""
    case = DelayConfig.of(delay, design=design, model_error=E, robot_model_error=F,
                       assumed_delay=assumed, payload_kg=payload, noise=noise, seed=seed,
                       friction=tuple(friction), saturate=saturate, **overrides)
    r = run_delay(DelayRunConfig(case)).record
    return {"design": design, "model_error": E, "robot_model_error": F,
            "assumed_delay_s": assumed, "payload_kg": payload, "noise_rad": noise,
            "friction": list(friction), "saturate": saturate, **box_scores(r),
            "wall_s": r["wall_s"]}


def box_scores(r: dict) -> dict:
    """The scoring keys of a box point from its ``armlab delay run`` record (or the
    sweep's subset of it)."""
    per = r.get("max_abs_error_per_joint_rad")
    whole = r.get("max_abs_error_since_arrival_per_joint_rad")
    return {"status": r["status"], "diverged_at_s": r.get("diverged_at_s"),
            "stop_reason": r.get("stop_reason"),
            "max_abs_error_rad": r.get("max_abs_error_rad"),
            "max_abs_error_S0_W1_rad": None if per is None else float(max(per[:-1])),
            "max_abs_error_per_joint_rad": per,
            "max_abs_error_since_arrival_rad": r.get("max_abs_error_since_arrival_rad"),
            "max_abs_error_since_arrival_S0_W1_rad": None if whole is None
            else float(max(whole[:-1])),
            "settling_time_s": r.get("settling_time_s")}


def summarize_box(rows) -> dict:
    """Worst max |e| without and with payload against the box's bounds, over the tail
    and (beside it) the whole run after the first torque arrival.

    A diverged point fails the bound (the worst is then None: JSON has no infinity); a
    "poor" point (it ran to the end above the ok bound) keeps its figure and is not
    "within" either: ``all_within`` needs every point "ok" and within the bound.
    """
    def worst(key, sel):
        v = [math.inf if r["status"] == "diverged" else r.get(key) for r in rows if sel(r)]
        v = [math.inf if x is None else x for x in v]
        return float(max(v)) if v and math.isfinite(max(v)) else None

    out = {}
    for name, sel, bound in (("no_payload", lambda r: r["payload_kg"] == 0,
                              BOUND_NO_PAYLOAD_RAD),
                             ("payload", lambda r: r["payload_kg"] > 0, BOUND_PAYLOAD_RAD)):
        w, w6 = worst("max_abs_error_rad", sel), worst("max_abs_error_S0_W1_rad", sel)
        count = {s: sum(1 for r in rows if sel(r) and r["status"] == s)
                 for s in ("ok", "poor", "diverged")}
        all_ok = count["poor"] == 0 and count["diverged"] == 0
        out[name] = {"points": sum(1 for r in rows if sel(r)), "worst_rad": w,
                     "worst_S0_W1_rad": w6, "bound_rad": bound,
                     "worst_since_arrival_rad": worst("max_abs_error_since_arrival_rad", sel),
                     "worst_since_arrival_S0_W1_rad": worst(
                         "max_abs_error_since_arrival_S0_W1_rad", sel),
                     "all_within": all_ok and w is not None and w <= bound,
                     "all_within_S0_W1": count["diverged"] == 0 and w6 is not None
                     and w6 <= bound,
                     "ok": count["ok"], "poor": count["poor"], "diverged": count["diverged"]}
    return out


#: The prototype's designs, as switches of the robust design (no observers).
LOCAL_ONLY = dict(design="robust", local_damping=0.0, local_observer=0.0, correction="none",
                  predictor_substeps=1)
LOCAL_DAMPED = dict(LOCAL_ONLY, local_damping=10.0)


def _run(duration: float = 6.0, path=None, **kw):
    res = run_delay(DelayRunConfig(DelayConfig.of(kw.pop("delay", 1.0), **kw), duration), path)
    return res.record, res.run, res.built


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
    """Each claim of the prototype, re-run (max |e| over [D + 3 s, end] or the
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
        ("robust, 1 kg payload", dict(design="robust", payload_kg=1.0)),
    ]
    rows = []
    for name, kw in cases:
        r, _, _ = _run(**kw)
        rows.append({"case": name, "status": r["status"], "diverged_at_s": r["diverged_at_s"],
                     "stop_reason": r["stop_reason"],
                     "max_abs_error_rad": r["max_abs_error_rad"],
                     "max_abs_error_since_arrival_rad": r["max_abs_error_since_arrival_rad"]})
    # the roll-out blows up here: JSON has no NaN, so a non-finite |P| is None
    v = uniform_damping_rollout(1.0)
    rows.append({"case": "roll-out with uniform damping 1 N m s/rad: max |P| after 1 s",
                 "value": v if math.isfinite(v) else None, "finite": math.isfinite(v)})
    return rows


# -- the linear analysis -----------------------------------------------------------

def growth_table(times) -> tuple[list[dict], dict]:
    """Largest sqrt(eig M^-1 (-dG/dq)) (1/s) along the path, with and without spring."""
    dyn, path = ArmDynamics("right"), PickPlacePath()
    rows = []
    for t in times:
        lin = linearize(dyn, path.q(t))
        links = replace(lin, K=lin.K_links)
        rows.append({"t_s": float(t), "growth_1_s": float(gravity_growth_rates(lin).max()),
                     "growth_links_only_1_s": float(gravity_growth_rates(links).max())})
    g = np.array([r["growth_1_s"] for r in rows])
    summary = {"median_1_s": float(np.median(g)), "worst_1_s": float(g.max()),
               "worst_t_s": float(times[int(g.argmax())]),
               "amplification_over_1_s": float(math.cosh(g.max()))}
    return rows, summary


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


def spec_of(cfg: DelayConfig, built) -> LoopSpec:
    """The LoopSpec of a configuration (read in its flat spelling) and its built diagram."""
    cfg = cfg.flat()
    return LoopSpec(
        delay_steps=built.config["delay_steps"],
        assumed_steps=built.config["assumed_delay_steps"],
        output_steps=built.config["output_delay_steps"], model_error=cfg["model_error"],
        robot_model_error=cfg["robot_model_error"], local_gravity=bool(cfg["local_gravity"]),
        local_damping=built.handles.local_damping_Nms,
        local_observer=float(cfg["local_observer"] or 0.0),
        correction="observer" if cfg["correction"] == "observer" else "none",
        alpha=cfg["alpha"], beta=cfg["beta"], observer_rate=cfg["observer_rate"],
        disturbance_rate=cfg["disturbance_rate"], disturbance_order=cfg["disturbance_order"],
        held_damping=cfg["correction"] != "seed")


def static_check(t_path: float, cfg: DelayConfig, step: float = 0.02,
                 duration: float = 8.0) -> dict:
    """A step of ``step`` rad on every joint at rest at q_des(t_path): the simulated
    error envelope per second against the linear map z+ = F z + g iterated from the
    same start, and the spectral radius."""
    q = PickPlacePath().q(t_path)
    res = run_delay(DelayRunConfig(cfg, duration), StepPath(q, step, duration))
    run, built = res.run, res.built
    e = np.abs(run.q_des - run.x[:, :q.size]).max(axis=1)
    sim = [float(e[(run.t >= s) & (run.t < s + 1)].max()) for s in range(int(run.t[-1]))]
    lin = linearize(ArmDynamics("right"), q, cfg.plant.payload_kg)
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
    return {"t_path_s": t_path, "status": res.record["status"],
            "diverged_at_s": res.record["diverged_at_s"],
            "sim_envelope_rad": sim, "linear_envelope_rad": linear,
            "radius": spectral_radius(lin, spec)}


def tolerance_table(times=(0.0, 1.5, 3.0, 4.5, 6.0)) -> list[dict]:
    """Per design: the largest remote (E) and robot-side (F) mass errors, each sign,
    and the largest delay mismatch (periods, to 0.3 s) with a stable linear loop at
    every configuration q_des(t)."""
    dyn, path = ArmDynamics("right"), PickPlacePath()
    lins = [linearize(dyn, path.q(t)) for t in times]
    rows = []
    for name, kw in (("seed", dict(design="seed")), ("local gravity only", LOCAL_ONLY),
                     ("local gravity + damping 10", LOCAL_DAMPED),
                     ("robust", dict(design="robust"))):
        cfg = DelayConfig.of(1.0, **kw)
        spec = spec_of(cfg, make_delay_diagram(cfg))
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
