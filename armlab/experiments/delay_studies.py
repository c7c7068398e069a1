"""The numerical studies behind ``armlab delay study`` (Chapter 3).

* :func:`run_case`: one closed-loop run with its figures of merit (a shorthand for
  :func:`armlab.experiments.delay_run.run_delay`).
* :func:`prediction_error_study`: each predictor scheme, integration method and step
  replayed along a logged closed loop: P(t_k) against the plant's X(t_k + D).
* :func:`equivalence_gap`: with a perfect model, the delayed loop for t >= D against
  the delay-free loop started from the same state at t = D.
* :func:`integration_study`: the plant's integration (continuous, error-controlled,
  or a discrete MultibodyPlant) against a tight reference.
* :func:`margin_study`: the linearized delay margin
  (:mod:`armlab.controllers.delay_margin`) over the path's configurations.
"""

from __future__ import annotations

import math
import time

import numpy as np

from armlab.controllers.delay_margin import (
    delay_margin_report,
    gravity_stiffness_eigenvalues,
    predictor_loop_radius,
    sampled_spectral_radius,
)
from armlab.controllers.predictor import make_predictor
from armlab.diagrams.delay import make_delay_diagram
from armlab.diagrams.delay_config import DEFAULT_PERIOD, DelayConfig
from armlab.simulation.delay import DEFAULT_ACCURACY, DEFAULT_INTEGRATOR, delay_watches, simulate_delay
from armlab.scoring.delay import prediction_error
from armlab.paths.pick_place import PickPlacePath
from armlab.simulation.simulate import run_simulation
from armlab.experiments.delay_run import DelayRunConfig, run_delay
from armlab.models.dynamics import ArmDynamics


def run_case(delay: float, predictor: str = "none", duration: float = 6.0, *,
             integrator: str = DEFAULT_INTEGRATOR, accuracy: float = DEFAULT_ACCURACY,
             path=None, **case):
    """One case of (3.7) as (result dict, run, built diagram).

    Args:
        delay: the input delay D, s (a whole number of periods Ts = 0.01 s).
        predictor: ``"none"``, ``"rollout"`` or ``"integral"``.
        duration: simulated time, s.
        integrator: the plant's Drake integrator.
        accuracy: its target accuracy, relative.
        path: the desired path (default: the arm's pick-and-place path).
        **case: further :class:`~armlab.diagrams.delay_config.DelayConfig` fields.
    """
    r = run_delay(DelayRunConfig(DelayConfig.of(delay, predictor, **case), duration, integrator,
                                 accuracy), path)
    return r.record, r.run, r.built


# -- predictor accuracy ----------------------------------------------------------

def prediction_error_study(run, built, schemes, delay: float) -> list[dict]:
    """Replay predictors along a logged loop: P(t_k) vs the plant's X(t_k + D).

    Args:
        run, built: a logged run (``DelayRun``) and its diagram; the commanded torques
            of the log are the inputs, the logged states the truth (the plant is
            integrated far more accurately than any predictor step).
        schemes: iterable of (name, method, substeps) with name "rollout"/"integral".
        delay: D, s.

    Returns:
        One row per scheme: max |error| in q (rad) and qd (rad/s), and the wall time
        per step (ms).
    """

    period = built.config["period_s"]
    N = int(round(delay / period))
    chain = built.handles.chain
    model = ArmDynamics(built.handles.model.arm, built.handles.model.options)
    n = chain.n
    u_init = np.asarray(built.handles.initial_input)
    tau = run.commanded
    K = min(tau.shape[0], run.x.shape[0] - N)
    rows = []
    for name, method, substeps in schemes:
        pred = make_predictor(name, model, period, N, method=method, substeps=substeps)
        s = pred.initial_state(run.x[0], u_init)
        err_q = err_v = 0.0
        start = time.perf_counter()
        for k in range(K):
            u_last = u_init if k == 0 else tau[k - 1]
            p = pred.step(s, run.x[k], u_last)
            d = p - run.x[k + N]
            err_q = max(err_q, float(np.abs(d[:n]).max()))
            err_v = max(err_v, float(np.abs(d[n:]).max()))
        wall = time.perf_counter() - start
        rows.append({"predictor": name, "method": method, "substeps": substeps,
                     "max_error_q_rad": err_q, "max_error_v_rad_s": err_v,
                     "step_ms": 1e3 * wall / max(K, 1), "steps": K})
    return rows


# -- the delayed loop with perfect prediction vs the delay-free loop ------------

def equivalence_gap(delay: float, predictor: str, method: str, substeps: int,
                    duration: float = 6.0, accuracy: float = DEFAULT_ACCURACY,
                    integrator: str = "runge_kutta5") -> dict:
    """max |X_delayed(t) - X_free(t)| over [D, end] with a perfect model (q in rad, qd
    in rad/s): with exact prediction, (3.7) is the delay-free loop shifted by D.

    The delay-free loop starts at t = D from the delayed loop's state X(D) (at rest
    at q0, held by the holding torque), on the same path and sample grid.
    """
    from pydrake.systems.analysis import ResetIntegratorFromFlags, Simulator


    built = make_delay_diagram(DelayConfig.of(delay, predictor, predictor_method=method,
                                           predictor_substeps=substeps))
    run = simulate_delay(built, duration, integrator=integrator, accuracy=accuracy)
    free = make_delay_diagram(DelayConfig.of(0.0, "none"))
    ctx = free.initial_context()
    k0 = int(np.argmin(np.abs(run.t - delay)))
    ctx.SetTime(float(run.t[k0]))
    free.plant.SetPositionsAndVelocities(free.plant.GetMyMutableContextFromRoot(ctx),
                                         run.x[k0])
    sim = Simulator(free.diagram, ctx)
    ResetIntegratorFromFlags(sim, integrator, DEFAULT_PERIOD)
    sim.get_mutable_integrator().set_target_accuracy(accuracy)
    outcome, sim = run_simulation(free.diagram, duration - run.t[k0], delay_watches(free),
                                  simulator=sim)
    log = free.log("state", sim.get_context())
    tf, xf = log.sample_times(), log.data().T
    m = min(len(tf), len(run.t) - k0)
    gap = np.abs(run.x[k0:k0 + m] - xf[:m])
    perr = prediction_error(run, delay, DEFAULT_PERIOD)
    return {"predictor": predictor, "method": method, "substeps": substeps,
            "delay_s": delay, "status_delayed": run.outcome.status,
            "status_free": outcome.status,
            "gap_q_rad": float(gap[:, :7].max()), "gap_v_rad_s": float(gap[:, 7:].max()),
            "prediction_error": perr}


# -- plant integration ------------------------------------------------------------

def integration_study(delay: float, predictor: str, cases, duration: float = 6.0) -> list[dict]:
    """Each (integrator, accuracy, max_step in s, plant_time_step in s; 0 = continuous)
    against the first case: the largest deviation of q (rad) and the real-time factor."""
    ref = None
    rows = []
    for integrator, accuracy, max_step, time_step in cases:
        built = make_delay_diagram(DelayConfig.of(delay, predictor, plant_time_step=time_step))
        run = simulate_delay(built, duration, integrator=integrator or DEFAULT_INTEGRATOR,
                             accuracy=accuracy or DEFAULT_ACCURACY, max_step=max_step)
        if ref is None:
            ref = run
        m = min(len(run.t), len(ref.t))
        rows.append({
            "integrator": integrator if time_step == 0 else f"discrete plant h={time_step:g}",
            "accuracy": accuracy, "max_step_s": max_step, "plant_time_step_s": time_step,
            "status": run.outcome.status, "wall_s": run.wall_s,
            "max_state_deviation_from_reference_rad": float(
                np.abs(run.x[:m, :7] - ref.x[:m, :7]).max()),
            "realtime_factor": duration / run.wall_s if run.wall_s > 0 else math.inf,
        })
    return rows


# -- delay margin along the path ----------------------------------------------------

def path_mode_stiffnesses(samples: int = 61) -> np.ndarray:
    """Eigenvalues of M^-1 dG/dq (1/s^2) at ``samples`` configurations along the
    desired path (with M of (2.2) and G of (2.6))."""

    dyn = ArmDynamics("right")
    path = PickPlacePath()
    return np.concatenate([gravity_stiffness_eigenvalues(dyn, path.q(t))
                           for t in np.linspace(0, path.duration, samples)])


def margin_study(alpha: float, beta: float, period: float = DEFAULT_PERIOD) -> dict:
    """The linearized delay margin, s (continuous and sampled), of kappa (3.72) with
    gains ``alpha``, ``beta`` (1/s) and period ``period`` (s), over the path's modes."""

    return delay_margin_report(alpha, beta, period, path_mode_stiffnesses())


def radius_curve(alpha: float, beta: float, max_delay: float, period: float = DEFAULT_PERIOD,
                 configurations: int = 13):
    """(delays in s, worst spectral radius over the path's modes) of the uncompensated
    loop; a radius >= 1 is unstable."""

    lams = np.unique(np.round(path_mode_stiffnesses(configurations), 6))
    steps = np.arange(0, int(round(max_delay / period)) + 1)
    kp, kd = alpha * beta, alpha + beta
    rho = [max(sampled_spectral_radius(kp, kd, lam, period, int(n)) for lam in lams)
           for n in steps]
    return steps * period, np.array(rho)


def mismatch_analysis(alpha: float, beta: float, delay: float,
                      period: float = DEFAULT_PERIOD) -> dict:
    """Linearized predictor loop (double-integrator mode, and the stiffest path mode)
    under the study's mismatches: the spectral radius (< 1 stable).

    Args:
        alpha: gain of kappa (3.72), 1/s.
        beta: gain of kappa (3.72), 1/s.
        delay: D, s.
        period: Ts, s.

    Returns:
        The radius per case, and ``tolerated_delay_mismatch_s``, the largest delay
        mismatch (s) the double-integrator mode tolerates.
    """

    kp, kd = alpha * beta, alpha + beta
    N = int(round(delay / period))
    lam_max = float(path_mode_stiffnesses(13).max())
    out = {"delay_s": delay, "kp": kp, "kd": kd, "stiffest_mode_1_s2": lam_max, "cases": []}
    for label, Nh, gain in (("exact", N, 1.0), ("assumed delay 0.9 D", round(0.9 * N), 1.0),
                            ("assumed delay 1.1 D", round(1.1 * N), 1.0),
                            ("assumed delay 0.99 D", round(0.99 * N), 1.0),
                            ("torque gain 1/1.1 (model +10 %)", N, 1 / 1.1),
                            ("torque gain 1/0.9 (model -10 %)", N, 1 / 0.9)):
        out["cases"].append({
            "case": label,
            "radius_double_integrator": predictor_loop_radius(kp, kd, period, N, Nh, 0.0,
                                                              input_gain=gain),
            "radius_stiffest_mode": predictor_loop_radius(kp, kd, period, N, Nh, lam_max,
                                                          input_gain=gain),
        })
    # the largest relative delay mismatch the double-integrator mode tolerates
    tol = 0
    for k in range(1, N):
        if max(predictor_loop_radius(kp, kd, period, N, N - k, 0.0),
               predictor_loop_radius(kp, kd, period, N, N + k, 0.0)) >= 1.0:
            break
        tol = k
    out["tolerated_delay_mismatch_s"] = tol * period
    return out
