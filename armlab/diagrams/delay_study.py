"""The studies behind ``armlab delay run`` / ``armlab delay study``.

* :func:`run_case`: one closed-loop run with its figures of merit (the JSON keys of
  ``armlab delay run``).
* :func:`prediction_error_study`: each predictor scheme, integration method and step
  replayed along a logged closed loop: P(t_k) against the plant's X(t_k + D).
* :func:`equivalence_gap`: with a perfect model, the delayed loop for t >= D against
  the delay-free loop started from the same state at t = D.
* :func:`integration_study`: the plant's integration (continuous, error-controlled,
  or a discrete MultibodyPlant) against a tight reference.
* :func:`margin_study`: the linearized delay margin (:mod:`delay_margin`) over the
  path's configurations.
"""

from __future__ import annotations

import math
import time

import numpy as np

from armlab.diagrams.delay import (
    DEFAULT_ACCURACY,
    DEFAULT_INTEGRATOR,
    DEFAULT_PERIOD,
    make_delay_diagram,
    simulate_experiment,
)
from armlab.errors import ArmlabInputError

#: The error window of the issue: [D + SETTLE_S, end].
SETTLE_S = 3.0


def check_case(delay: float, duration: float, path_duration: float) -> None:
    """Reject a delay that leaves nothing to track: the path is over before any torque
    computed by the controller reaches the arm."""
    if delay >= min(duration, path_duration):
        raise ArmlabInputError(
            f"delay {delay!r} s is not shorter than the run ({duration!r} s) and the path "
            f"({path_duration!r} s): no computed torque would reach the arm while it moves")


def metrics(run, delay: float, effort_limits=None) -> dict:
    """Figures of merit of one run."""
    q, qd = run.x[:, :7], run.q_des
    err = qd - q
    t = run.t
    window = t >= delay + SETTLE_S - 1e-9
    ok = run.outcome.status == "ok"
    out = {
        "status": run.outcome.status,
        "diverged_at_s": None if ok else float(run.outcome.t_end),
        "divergence_reason": run.outcome.reason,
        "t_end_s": float(run.outcome.t_end),
        "error_window_s": [delay + SETTLE_S, float(t[-1]) if t.size else None],
        "max_abs_error_rad": None, "rms_error_rad": None,
        "max_abs_error_per_joint_rad": None,
        "max_abs_error_whole_run_rad": float(np.abs(err).max()) if err.size else None,
        "peak_torque_Nm": (np.abs(run.applied).max(axis=0).tolist()
                           if run.applied.size else None),
        "peak_torque_time_s": (float(run.t_hold[np.abs(run.applied).max(axis=1).argmax()])
                               if run.applied.size else None),
        "first_torque_arrival_s": float(delay),
        "wall_s": float(run.wall_s),
    }
    if ok and window.any():
        e = err[window]
        out["max_abs_error_rad"] = float(np.abs(e).max())
        out["rms_error_rad"] = float(np.sqrt(np.mean(e ** 2)))
        out["max_abs_error_per_joint_rad"] = np.abs(e).max(axis=0).tolist()
    if effort_limits is not None and run.applied.size:
        out["peak_over_effort_limit"] = bool(np.any(np.abs(run.applied).max(axis=0)
                                                    > effort_limits))
    if run.prediction.size and delay > 0:
        out["max_prediction_error"] = prediction_error(run, delay)
    return out


def prediction_error(run, delay: float) -> dict | None:
    """max |P(t_k) - X(t_k + D)| over the run (q in rad, qd in rad/s)."""
    period = float(np.median(np.diff(run.t))) if run.t.size > 1 else DEFAULT_PERIOD
    N = int(round(delay / period))
    k = np.arange(run.prediction.shape[0])
    k = k[k + N < run.x.shape[0]]
    if not k.size:
        return None
    d = run.prediction[k] - run.x[k + N]
    return {"q_rad": float(np.abs(d[:, :7]).max()), "v_rad_s": float(np.abs(d[:, 7:]).max())}


def run_case(delay: float, predictor: str = "none", duration: float = 6.0, *,
             integrator: str = DEFAULT_INTEGRATOR, accuracy: float = DEFAULT_ACCURACY,
             **kwargs):
    """Build, run and score one case; returns (result dict, run, experiment)."""
    from armlab.diagrams.pick_place_path import PickPlacePath

    path = kwargs.pop("path", None) or PickPlacePath()
    check_case(delay, duration, path.duration)
    start = time.perf_counter()
    exp = make_delay_diagram(delay, predictor, path=path, **kwargs)
    run = simulate_experiment(exp, duration, integrator=integrator, accuracy=accuracy)
    result = {"delay_s": float(delay), "predictor": predictor, "duration_s": float(duration)}
    result.update(exp.config)
    result.update(metrics(run, delay, effort_limits=_effort_limits(exp)))
    result["build_and_run_wall_s"] = time.perf_counter() - start
    result["plant_integrator"] = (integrator if exp.config["plant_time_step_s"] == 0
                                  else "discrete")
    result["plant_accuracy"] = accuracy
    return result, run, exp


def _effort_limits(exp):
    plant = exp.plant
    return np.array([plant.get_joint_actuator(i).effort_limit()
                     for i in plant.GetJointActuatorIndices()])


# -- predictor accuracy ----------------------------------------------------------

def prediction_error_study(run, exp, schemes, delay: float) -> list[dict]:
    """Replay predictors along a logged loop: P(t_k) vs the plant's X(t_k + D).

    Args:
        run, exp: a logged run (``DelayRun``) and its experiment; the commanded torques
            of the log are the inputs, the logged states the truth (the plant is
            integrated far more accurately than any predictor step).
        schemes: iterable of (name, method, substeps) with name "rollout"/"integral".
        delay: D, s.

    Returns:
        One row per scheme: max |error| in q and qd, and the wall time per step.
    """
    from armlab.controllers.predictor import make_predictor
    from armlab.models.dynamics import ArmDynamics

    period = exp.config["period_s"]
    N = int(round(delay / period))
    model = ArmDynamics("right", _model_options(exp))
    u_init = np.asarray(exp.initial_input)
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
            err_q = max(err_q, float(np.abs(d[:7]).max()))
            err_v = max(err_v, float(np.abs(d[7:]).max()))
        wall = time.perf_counter() - start
        rows.append({"predictor": name, "method": method, "substeps": substeps,
                     "max_error_q_rad": err_q, "max_error_v_rad_s": err_v,
                     "step_ms": 1e3 * wall / max(K, 1), "steps": K})
    return rows


def _model_options(exp):
    """The model options the experiment was built with."""
    from armlab.models.options import ModelOptions
    from armlab.models.spring import S1SpringParams

    d = exp.config["model_options"]
    return ModelOptions(hand=d["hand"], damping=d["damping"],
                        spring=None if d["spring"] is None else S1SpringParams(**d["spring"]),
                        gravity=d["gravity_m_s2"], urdf=d["urdf"])


# -- the delayed loop with perfect prediction vs the delay-free loop ------------

def equivalence_gap(delay: float, predictor: str, method: str, substeps: int,
                    duration: float = 6.0, accuracy: float = DEFAULT_ACCURACY,
                    integrator: str = "runge_kutta5") -> dict:
    """max |X_delayed(t) - X_free(t)| over [D, end] with a perfect model.

    The delay-free loop starts at t = D from the delayed loop's state X(D) (at rest
    at q0, held by the holding torque), on the same path and sample grid.
    """
    from pydrake.systems.analysis import ResetIntegratorFromFlags, Simulator

    from armlab.diagrams.delay import delay_watches
    from armlab.diagrams.simulate import run_simulation

    exp = make_delay_diagram(delay, predictor, predictor_method=method,
                             predictor_substeps=substeps)
    run = simulate_experiment(exp, duration, integrator=integrator, accuracy=accuracy)
    free = make_delay_diagram(0.0, "none")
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
    log = free.loggers["state"].FindLog(sim.get_context())
    tf, xf = log.sample_times(), log.data().T
    m = min(len(tf), len(run.t) - k0)
    gap = np.abs(run.x[k0:k0 + m] - xf[:m])
    perr = prediction_error(run, delay)
    return {"predictor": predictor, "method": method, "substeps": substeps,
            "delay_s": delay, "status_delayed": run.outcome.status,
            "status_free": outcome.status,
            "gap_q_rad": float(gap[:, :7].max()), "gap_v_rad_s": float(gap[:, 7:].max()),
            "prediction_error": perr}


# -- plant integration ------------------------------------------------------------

def integration_study(delay: float, predictor: str, cases, duration: float = 6.0) -> list[dict]:
    """Each (integrator, accuracy, max_step, plant_time_step) against the first case."""
    ref = None
    rows = []
    for integrator, accuracy, max_step, time_step in cases:
        exp = make_delay_diagram(delay, predictor, plant_time_step=time_step)
        run = simulate_experiment(exp, duration, integrator=integrator or DEFAULT_INTEGRATOR,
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
    """Eigenvalues of M^-1 dG/dq at configurations along the desired path."""
    from armlab.controllers.delay_margin import gravity_stiffness_eigenvalues
    from armlab.diagrams.pick_place_path import PickPlacePath
    from armlab.models.dynamics import ArmDynamics

    dyn = ArmDynamics("right")
    path = PickPlacePath()
    return np.concatenate([gravity_stiffness_eigenvalues(dyn, path.q(t))
                           for t in np.linspace(0, path.duration, samples)])


def margin_study(alpha: float, beta: float, period: float = DEFAULT_PERIOD) -> dict:
    """The linearized delay margin (continuous and sampled) over the path's modes."""
    from armlab.controllers.delay_margin import delay_margin_report

    return delay_margin_report(alpha, beta, period, path_mode_stiffnesses())


def radius_curve(alpha: float, beta: float, max_delay: float, period: float = DEFAULT_PERIOD,
                 configurations: int = 13):
    """(delays, worst spectral radius over the path's modes) of the uncompensated loop."""
    from armlab.controllers.delay_margin import sampled_spectral_radius

    lams = np.unique(np.round(path_mode_stiffnesses(configurations), 6))
    steps = np.arange(0, int(round(max_delay / period)) + 1)
    kp, kd = alpha * beta, alpha + beta
    rho = [max(sampled_spectral_radius(kp, kd, lam, period, int(n)) for lam in lams)
           for n in steps]
    return steps * period, np.array(rho)


def mismatch_analysis(alpha: float, beta: float, delay: float,
                      period: float = DEFAULT_PERIOD) -> dict:
    """Linearized predictor loop (double-integrator mode, and the stiffest path mode)
    under the study's mismatches: the spectral radius (< 1 stable)."""
    from armlab.controllers.delay_margin import predictor_loop_radius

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
