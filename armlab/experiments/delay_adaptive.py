"""Adaptive delay compensation compared with fixed and exact models
(``armlab delay adaptive``).

For each delay D, design (the seed's and the robust one) and remote link-mass error E,
with an unknown payload: the fixed wrong model (``adaptive="none"``), the BaLSI-updated
model (``"balsi"``) and the exact one (``"exact"``), each run as ``armlab delay run
--design ... --adaptive ...`` would.
"""

from __future__ import annotations

from dataclasses import dataclass

from armlab.diagrams.delay_config import DelayConfig
from armlab.experiments.delay_run import DelayRunConfig, run_delay

KEYS = ("status", "diverged_at_s", "max_abs_error_rad", "max_abs_error_last_2s_rad",
        "torque_prediction_rms_Nm", "torque_rms_Nm", "trigger_times_s",
        "torque_prediction_rms_after_event_Nm", "base_parameters", "wall_s",
        "max_abs_error_since_arrival_rad", "stop_reason", "identified_torque_rms_Nm",
        "torque_prediction_rel", "torque_prediction_rel_presented",
        "torque_prediction_rel_after_event")


@dataclass(frozen=True)
class AdaptiveStudyConfig:
    """The adaptive comparison's grid.

    Attributes:
        delays: input delays D, s.
        designs: designs compared.
        model_errors: remote link-mass errors.
        payload_kg: the unknown payload.
        adaptive: the adaptations compared.
    """

    delays: tuple = (0.5, 0.8, 1.0)
    designs: tuple = ("seed", "robust")
    model_errors: tuple = (-0.2, 0.2)
    payload_kg: float = 1.0
    adaptive: tuple = ("none", "balsi", "exact")


def _study_row(job: tuple) -> dict:
    """One row of the study: (D, design, E, payload, adaptation) run as ``delay run``."""
    D, design, E, payload, ad = job
    case = DelayConfig.of(D, design=design, model_error=E, payload_kg=payload, adaptive=ad)
    r = run_delay(DelayRunConfig(case)).record
    row = {"delay_s": D, "design": design, "model_error": E, "payload_kg": payload,
           "adaptive": ad}
    row.update({k: r.get(k) for k in KEYS})
    return row


def run_adaptive_study(config: AdaptiveStudyConfig, executor=None) -> list[dict]:
    """One row per (D, design, E, adaptation), in that order; ``executor`` (a process
    pool, :func:`armlab.batch.runner.shared_pool`) runs them side by side (each run is
    a function of its row alone, so the rows do not depend on it)."""
    jobs = [(D, design, E, config.payload_kg, ad) for D in config.delays
            for design in config.designs for E in config.model_errors
            for ad in config.adaptive]
    if executor is None:
        return [_study_row(job) for job in jobs]
    return list(executor.map(_study_row, jobs))
