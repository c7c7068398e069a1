"""Every arm of the gallery (:mod:`armlab.models.gallery`), run through what armlab is
for: the model check, the regressor, the delay loop and BaLSI.

Per arm (:func:`run_gallery`):

* ``verify``: the three-way dynamics check (Drake, the Euler-Lagrange oracle,
  Pinocchio), its largest relative disagreement;
* ``regressor``: the base-parameter count and the regressor's residual;
* ``delay``: ``armlab delay run`` for each design, delay and link-mass error asked
  for, plus the delay-free exact-model loop (predictor none, D = 0) whose max |e| over
  *the same* part of the motion (the tail window [D + 3 s, end] of the path without
  its start hold) is the reference of the ratio. Every arm runs one design rule: the
  path holds its start for D (``--start-hold D``) and the robust design's local loop
  holds the arm on the predicted state (``--local-reference on``), Baxter's right arm
  too (whose ``armlab delay run`` default keeps the seed's timing and design);
* ``balsi``: ``armlab balsi run --case pick-place`` on the arm's generic path (+30 %
  links, 1 kg payload at the chain's end effector).

A check the loader or a config refuses is recorded with its one-line reason, not
raised. Arms run in ``workers`` processes; the rows come back in the gallery's order,
and each run depends on its own inputs only.
"""

from __future__ import annotations

import multiprocessing as mp
import time
from dataclasses import dataclass, field

from armlab.errors import ArmlabInputError
from armlab.models.gallery import ARMS, gallery_arm, gallery_root
from armlab.models.random_arm import RandomArm, random_arm
from armlab.validation import positive_int

CHECKS = ("verify", "regressor", "delay", "balsi")
#: Delay-run keys a gallery row keeps (the JSON of ``armlab delay run``).
DELAY_KEYS = ("status", "t_end_s", "divergence_reason", "stop_reason", "max_abs_error_rad",
              "max_abs_error_per_joint_rad", "max_abs_error_since_arrival_rad",
              "max_abs_error_whole_run_rad", "start_hold_s", "settling_time_s",
              "peak_over_effort_limit")
#: BaLSI keys a gallery row keeps (the JSON of ``armlab balsi run``).
BALSI_KEYS = ("status", "t_end_s", "divergence_reason", "stop_reason", "trigger_times_s",
              "torque_prediction_rms_Nm", "identified_torque_rms_Nm",
              "torque_prediction_rel", "torque_prediction_rel_after_event",
              "tracking_error_last_2s_rad", "max_abs_angle_error_rad")


@dataclass(frozen=True)
class GalleryConfig:
    """Which arms, checks and delay runs.

    Attributes:
        arms: gallery names, or ``random_<index>`` for a generated arm (default: all
            of ``armlab.models.gallery.ARMS``).
        checks: a subset of :data:`CHECKS`.
        designs: delay-loop designs (``seed``, ``robust``, ``impedance``).
        delays: input delays D, s.
        model_errors: remote link-mass errors (0.1 for +10 %).
        verify_samples: random states of the model check.
        workers: processes.
        generated: how many generated arms follow the named ones
            (:class:`~armlab.models.random_arm.RandomArm` 0 .. generated - 1).
    """

    arms: tuple = ()
    checks: tuple = CHECKS
    designs: tuple = ("robust",)
    delays: tuple = (1.0,)
    model_errors: tuple = (0.0, 0.1)
    verify_samples: int = 50
    workers: int = 1
    generated: int = 0

    def __post_init__(self):
        for name in self.arms:
            entry(name)
        if isinstance(self.generated, bool) or not isinstance(self.generated, int) \
                or self.generated < 0:
            raise ArmlabInputError(f"generated arms must be an integer >= 0, "
                                   f"got {self.generated!r}")
        for c in self.checks:
            if c not in CHECKS:
                raise ArmlabInputError(f"unknown check {c!r}; choose from {', '.join(CHECKS)}")
        positive_int("verify samples", self.verify_samples)
        positive_int("workers", self.workers)

    def selected(self) -> tuple:
        named = tuple(entry(a) for a in self.arms) if self.arms else ARMS
        return named + tuple(RandomArm(k) for k in range(self.generated))


def entry(name: str):
    """The gallery arm or the generated arm (``random_<index>``) called ``name``."""
    return random_arm(name) or gallery_arm(name)


def _refused(fn):
    try:
        return fn()
    except ArmlabInputError as exc:
        return {"refused": str(exc)}


def _verify(arm, opts, config) -> dict:
    from armlab.experiments.model import VerifyConfig, verify_model

    r = verify_model(VerifyConfig(options=opts, samples=config.verify_samples)).to_json()
    worst = max(v for k, v in r.items() if k.startswith("max_rel_err")
                and isinstance(v, float))
    return {"max_rel_err": worst, "wall_s": r.get("wall_s")}


def _regressor(arm, opts, config) -> dict:
    from armlab.experiments.model import RegressorConfig, regressor_report

    r = regressor_report(RegressorConfig(options=opts, samples=60)).to_json()
    rel = r["max_abs_residual"] / r["largest_term"] if r.get("largest_term") else None
    return {"base_parameters": r["base_parameters"], "parameters": r["parameters"],
            "max_rel_residual": rel}


def _delay(arm, opts, config) -> dict:
    from armlab.diagrams.delay_config import DelayConfig
    from armlab.scoring.delay import SETTLE_S, window_error
    from armlab.experiments.delay_run import DelayRunConfig, run_delay

    free = run_delay(DelayRunConfig(DelayConfig.of(0.0, "none", options=opts)))
    out = {"delay_free": {k: free.record.get(k) for k in DELAY_KEYS}, "runs": []}
    for design in config.designs:
        for D in config.delays:
            # the delay-free loop over this delay's tail window: the ratio's reference
            ref = window_error(free.run, D + SETTLE_S)
            for E in config.model_errors:
                rec = _refused(lambda: run_delay(DelayRunConfig(DelayConfig.of(
                    D, design=design, model_error=E, options=opts, start_hold=D,
                    local_reference="on"))).record)
                row = {"design": design, "delay_s": D, "model_error": E,
                       **{k: rec.get(k) for k in DELAY_KEYS + ("refused",) if k in rec}}
                tail = rec.get("max_abs_error_rad")
                row["delay_free_same_window_rad"] = ref
                row["ratio_to_delay_free"] = (tail / ref if tail is not None and ref
                                              else None)
                out["runs"].append(row)
    return out


def _balsi(arm, opts, config) -> dict:
    from armlab.experiments.balsi_arm import BalsiArmConfig, run_balsi_arm

    s = run_balsi_arm(BalsiArmConfig(case="pick-place", options=opts)).to_json()
    return {k: s[k] for k in BALSI_KEYS if k in s}


_RUNNERS = {"verify": _verify, "regressor": _regressor, "delay": _delay, "balsi": _balsi}


def run_arm(name: str, config: GalleryConfig) -> dict:
    """One gallery row: the arm and each check's figures (or its refusal)."""
    arm = entry(name)
    start = time.perf_counter()
    row = {"arm": arm.describe()}
    try:
        opts = arm.options() if isinstance(arm, RandomArm) else arm.options(gallery_root())
        from armlab.models.dynamics import ArmDynamics

        row["dof"] = ArmDynamics("right", opts).n
    except ArmlabInputError as exc:
        return {**row, "refused": str(exc)}
    for check in config.checks:
        row[check] = _refused(lambda: _RUNNERS[check](arm, opts, config))
    row["wall_s"] = time.perf_counter() - start
    return row


def _pool_row(args):
    return run_arm(*args)


@dataclass
class GalleryResult:
    """The rows of :func:`run_gallery`, in the gallery's order."""

    rows: list
    config: GalleryConfig = field(default_factory=GalleryConfig)

    def to_json(self) -> dict:
        return {"package": "example-robot-data", "rows": self.rows}


def run_gallery(config: GalleryConfig = GalleryConfig()) -> GalleryResult:
    """Run every selected arm (module docstring)."""
    gallery_root()  # the package is there, or one line saying how to get it
    tasks = [(a.name, config) for a in config.selected()]
    if config.workers > 1 and len(tasks) > 1:
        with mp.get_context("fork").Pool(config.workers) as pool:
            rows = pool.map(_pool_row, tasks, chunksize=1)
    else:
        rows = [_pool_row(t) for t in tasks]
    return GalleryResult(rows, config)
