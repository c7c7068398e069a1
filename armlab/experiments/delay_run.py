"""One delayed closed loop of Chapter 3: build, simulate, score, and (optionally)
write its figures and logs."""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from armlab.diagrams.built import BuiltDiagram
from armlab.diagrams.delay import make_delay_diagram, resolve_arm
from armlab.diagrams.delay_adaptive import adaptive_metrics
from armlab.diagrams.delay_config import DelayConfig
from armlab.simulation.delay_kernel import run_kernel, unsupported
from armlab.simulation.delay_kernel_network import ticks_phrase
from armlab.simulation.delay import DelayRun, default_integrator, simulate_delay
from armlab.scoring.delay import metrics
from armlab.diagrams.delay_scenario import dump_scenario
from armlab.paths.pick_place import DURATION
from armlab.scoring.tracking import DEFAULT_OK_BOUND_RAD
from armlab.errors import ArmlabInputError
from armlab.experiments.result import Result
from armlab.figures import delay as figs
from armlab.figures.replay import arm_replay_kwargs, write_replay_html
from armlab.io import atomic_save_npz, write_result_json
from armlab.validation import positive_float

#: How a run is simulated: ``"diagram"`` (the Drake diagram, the reference),
#: ``"kernel"`` (the compiled loop of :mod:`armlab.simulation.delay_kernel`; a config it
#: does not cover is refused), ``"auto"`` (the kernel where it covers the config and
#: no Drake integrator is asked for, else the diagram; the record says which ran and why).
BACKENDS = ("auto", "diagram", "kernel")

#: Longest run, s: ten path lengths. Past the path's end the desired state is at rest,
#: so a longer run only adds the hold of the last pose, while its wall time grows with
#: the simulated time: a slip such as ``--duration 1e6`` is refused, not run for days.
MAX_DURATION_S = 10.0 * DURATION


@dataclass(frozen=True)
class DelayRunConfig:
    """One run of the delayed loop (3.7): which loop, for how long, how integrated.

    Attributes:
        case: the loop (:class:`~armlab.diagrams.delay_config.DelayConfig`: the input
            delay D in s, the predictor, the gains, model errors, noise).
        duration: simulated time, s (default None: the path's length with its start
            hold, 6 s on Baxter's path, hold + 6 s on the generic path, so the motion
            completes; at most :data:`MAX_DURATION_S`).
        integrator: the continuous plant's Drake integrator (default
            :func:`~armlab.simulation.delay.default_integrator`: ``"runge_kutta5"``,
            error-controlled, steps capped at Ts; velocity-implicit Euler for a stiff
            friction plant).
        accuracy: its target accuracy, relative (default 1e-6; 1e-4 implicit).
        ok_bound: the tail max |e| (rad) above which a completed run is ``"poor"``, not
            ``"ok"`` (default :data:`~armlab.scoring.tracking.DEFAULT_OK_BOUND_RAD`,
            0.1 rad: 10 cm at the arm's 1 m reach).
        backend: one of :data:`BACKENDS` (default ``"diagram"``, the reference).
    """

    case: DelayConfig
    duration: float | None = None
    integrator: str | None = None
    accuracy: float | None = None
    ok_bound: float = DEFAULT_OK_BOUND_RAD
    backend: str = "diagram"

    def __post_init__(self):
        positive_float("ok bound", self.ok_bound)
        if self.backend not in BACKENDS:
            raise ArmlabInputError(f"unknown backend {self.backend!r}; choose from "
                                   f"{', '.join(BACKENDS)}")
        if self.duration is None:  # the path's own length (run_duration)
            return
        positive_float("duration", self.duration)
        if self.duration > MAX_DURATION_S:
            raise ArmlabInputError(
                f"duration {self.duration!r} s is longer than {MAX_DURATION_S:g} s, ten "
                f"times the {DURATION:g} s pick-and-place path: after the path the arm only "
                "holds its last pose")


@dataclass
class DelayResult(Result):
    """A run's figures of merit, its logs and the diagram it ran.

    Attributes:
        record: the JSON record of ``armlab delay run`` (``status``, ``stop_reason``,
            ``diverged_at_s``, ``max_abs_error_rad`` and ``rms_error_rad`` over
            [D + 3 s, end] in rad, ``max_abs_error_since_arrival_rad`` over [D, end],
            ``settling_time_s``,
            ``peak_torque_Nm`` per joint in N m, wall times in s, ...).
        run: the logs (:class:`~armlab.simulation.delay.DelayRun`: t in s, states in
            rad and rad/s, torques in N m).
        built: the diagram (:class:`~armlab.diagrams.built.BuiltDiagram`), or on the
            kernel backend its record and handles
            (:class:`~armlab.simulation.delay_kernel.KernelBuilt`).
        case: the loop's config (written beside the results as ``<stem>.scenario.yaml``,
            which ``armlab delay run --scenario`` reads back).
    """

    record: dict
    run: DelayRun
    built: BuiltDiagram
    case: DelayConfig | None = None

    @property
    def status(self) -> str:
        """``"ok"`` (it tracks: tail max |e| within the ok bound), ``"poor"`` (it ran
        to the end above the bound) or ``"diverged"`` (a watch stopped the run)."""
        return self.record["status"]

    @property
    def max_abs_error_rad(self) -> float | None:
        """max |q_des - q| over [D + 3 s, end], rad (None if the run diverged)."""
        return self.record["max_abs_error_rad"]


    def write_replay(self, path: str | Path):
        """A self-contained HTML replay of the run (the desired pose as a ghost); a run
        that diverged is replayed up to where its state was last finite.

        Returns:
            The page's :class:`~armlab.figures.replay.ReplayInfo` (path, size, frames).
        """

        run, n = self.run, self.run.q_des.shape[1]
        ok = np.all(np.isfinite(run.x[:, :n]), axis=1)
        k = int(np.argmin(ok)) if not ok.all() else ok.size
        model = self.built.handles.model
        label = run_label(self.record)
        return write_replay_html(path, run.t[:k], run.x[:k, :n], q_des=run.q_des[:k],
                                 title=f"armlab delay run: {label}",
                                 **arm_replay_kwargs(model.arm, model.options))

    def write(self, out: str | Path, stem: str = "run") -> list[str]:
        """Figures (joint paths, torques, errors, prediction error), ``<stem>.npz`` and
        ``<stem>.json`` (timings apart) into folder ``out``.

        Returns:
            The names of the files written.
        """

        out = Path(out)
        r, run = self.record, self.run
        label = run_label(r)
        files = [
            figs.joint_paths([(label, run)], out / "joint_paths.png", f"Joint paths, {label}"),
            figs.torques([(label, run)], out / "torques.png", f"Applied torques, {label}"),
            figs.tracking_errors(run, out / "tracking_errors.png", f"Tracking errors, {label}"),
        ]
        if run.prediction.size and r["predictor"] != "none":
            files.append(figs.prediction_errors([(label, run, r["delay_s"])],
                                                out / "prediction_error.png",
                                                f"Prediction error, {label}"))
        atomic_save_npz(out / f"{stem}.npz", t=run.t, x=run.x, q_des=run.q_des,
                        t_hold=run.t_hold, commanded_torque=run.commanded,
                        applied_torque=run.applied, prediction=run.prediction,
                        **({} if run.disturbance is None
                           else {"disturbance_estimate": run.disturbance}))
        names = [Path(f).name for f in files] + [f"{stem}.npz", f"{stem}.json"]
        if self.case is not None:
            names.append(dump_scenario(self.case, out / f"{stem}.scenario.yaml").name)
        self.record["files"] = names
        write_result_json(out / f"{stem}.json", self.record)
        return names


def run_label(r: dict) -> str:
    """What ran, for titles: delay, design, predictor, remote model error, payload."""
    label = f"D = {r['delay_s']:g} s, {r['design']} design, predictor {r['predictor']}"
    if r.get("model_error"):
        label += f", model {r['model_error']:+.0%}"
    if r.get("payload_kg"):
        label += f", payload {r['payload_kg']:g} kg"
    return label


def check_duration(config: DelayRunConfig, path) -> None:
    """Reject a delay that leaves nothing to track: the path is over before any torque
    computed by the controller reaches the arm.

    Raises:
        ArmlabInputError: D (s) is not shorter than the run and the path (s).
    """
    delay = config.case.delay
    duration = run_duration(config, path)
    if delay >= min(duration, path.duration):
        raise ArmlabInputError(
            f"delay {delay!r} s is not shorter than the run ({duration!r} s) and the "
            f"path ({path.duration!r} s): no computed torque would reach the arm while it "
            "moves")


def run_duration(config: DelayRunConfig, path) -> float:
    """The simulated time, s: the one asked for, or the path's own length (its start
    hold included, so the motion completes).

    Raises:
        ArmlabInputError: the default would be longer than :data:`MAX_DURATION_S`.
    """
    if config.duration is not None:
        return float(config.duration)
    duration = float(path.duration)
    if duration > MAX_DURATION_S:
        raise ArmlabInputError(f"the path with its start hold lasts {duration:g} s, longer "
                               f"than {MAX_DURATION_S:g} s (--start-hold too long)")
    return duration


def choose_backend(config: DelayRunConfig, duration: float) -> tuple[str, str]:
    """(backend that runs, why) for ``config`` (:data:`BACKENDS`).

    Raises:
        ArmlabInputError: ``"kernel"`` asked for a config it does not cover (one line
            naming what).
    """
    if config.backend == "diagram":
        return "diagram", "asked for"
    why = unsupported(config.case, duration)
    if config.backend == "kernel":
        if why is not None:
            raise ArmlabInputError(f"--backend kernel does not cover {why}; use "
                                   "--backend diagram or auto")
        if config.integrator is not None or config.accuracy is not None:
            raise ArmlabInputError("--backend kernel steps at its own fixed step; an "
                                   "integrator or accuracy is the diagram's (--backend "
                                   "diagram)")
        return "kernel", "asked for" + ticks_phrase(config.case)
    if why is not None:
        return "diagram", f"the kernel does not cover {why}"
    if config.integrator is not None or config.accuracy is not None:
        return "diagram", "a Drake integrator or accuracy was asked for"
    return "kernel", "auto: the kernel covers this config" + ticks_phrase(config.case)


def network_for_run(case: DelayConfig, duration: float) -> DelayConfig:
    """``case`` with its network's tables drawn for the run's ``duration`` (the
    network's ``horizon``), so that what the record counts (lost and late packets,
    uncovered slots, stale reads) is what happened during the run. The packets are
    drawn from the seed and their indices, so the run's own packets are the same
    whatever the horizon."""
    net = case.timing.network
    if net is None or net.horizon == duration:
        return case
    return replace(case, timing=replace(case.timing, network=replace(net, horizon=duration)))


def run_delay(config: DelayRunConfig, path=None) -> DelayResult:
    """Build, simulate and score one case of (3.7) (the JSON of ``armlab delay run``).

    The controller is kappa (3.72) acting on the prediction P(t) = X(t + D) of the
    chosen scheme (roll-out, or the integral (3.8)-(3.9)), or on X(t) without one.

    Args:
        config: the case and how to simulate it.
        path: the desired path (default: the arm's with the case's start hold, see
            :meth:`armlab.diagrams.delay_config.DelayConfig.path`).

    Returns:
        The scored run; a run that diverged is a result too (``status "diverged"``).
    """
    start = time.perf_counter()
    arm = resolve_arm(config.case, path)  # once: the duration and the diagram need it
    path = arm.path
    check_duration(config, path)
    duration = run_duration(config, path)
    config = replace(config, case=network_for_run(config.case, duration))
    backend, why = choose_backend(config, duration)
    if backend == "kernel":
        run, built = run_kernel(config.case, duration, path)
    else:
        built = make_delay_diagram(config.case, arm=arm)
        run = simulate_delay(built, duration, integrator=config.integrator,
                             accuracy=config.accuracy)
    record = {"delay_s": float(config.case.delay), "predictor": config.case.predictor,
              "duration_s": duration, "backend": backend, "backend_reason": why}
    record.update(built.config)
    record.update(metrics(run, built, config.ok_bound))
    if built.config["adaptive"] != "none":
        record.update(adaptive_metrics(built, run, config.case.seed))
    record["build_and_run_wall_s"] = time.perf_counter() - start
    discrete = built.config["plant_time_step_s"] != 0
    record["plant_integrator"] = "discrete" if discrete else run.integrator
    record["plant_accuracy"] = None if backend == "kernel" else (
        config.accuracy or default_integrator(built)[1])
    record["plant_steps"] = run.steps
    return DelayResult(record, run, built, config.case)
