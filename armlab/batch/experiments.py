"""Batch entry points of the experiment kinds (see :mod:`armlab.batch.kinds`).

Each takes the checked parameters and the scenario's seed, calls the experiment layer
(:mod:`armlab.experiments`) and returns a JSON-ready dict with a ``status``. They
build their own Drake objects, so they run in any worker.
"""

from __future__ import annotations

from armlab.diagrams.delay_config import DelayConfig, delay_steps
from armlab.experiments.balsi import BalsiConfig, run_balsi
from armlab.experiments.delay_run import DelayRunConfig, run_delay
from armlab.experiments.energy_optimize import ESSettings, OptimizeConfig, run_optimize
from armlab.experiments.energy_setup import EnergySetup
from armlab.experiments.workspace import WorkspaceConfig, run_workspace
from armlab.models.dynamics import ArmDynamics
from armlab.models.options import ModelOptions


def delay_case(params: dict, seed: int) -> tuple[DelayConfig, float | None]:
    """(the loop, its assumed delay D^ or None: D) of a kind ``delay`` scenario's
    checked parameters."""
    period = float(params["period"])
    delay = float(params["delay"])
    delay_steps("delay", delay, period)
    assumed = None
    if params["assumed_delay_factor"] != 1.0:
        # the assumed delay must also be whole periods: take the nearest, and say so
        assumed = round(params["assumed_delay_factor"] * delay / period) * period
    case = DelayConfig.of(delay, params["predictor"], period=period,
                       model_error=float(params["model_error"]),
                       payload_kg=float(params["payload_kg"]), assumed_delay=assumed,
                       noise=float(params["noise"]), seed=seed,
                       predictor_method=params["method"] or None, design=params["design"],
                       robot_model_error=float(params["robot_model_error"]),
                       friction=(float(params["friction_viscous"]),
                                 float(params["friction_coulomb"])),
                       saturate=bool(params["saturate"]), quantize=float(params["quantize"]),
                       output_delay=float(params["output_delay"]),
                       adaptive=params["adaptive"],
                       rotor_inertia=_rotor(params.get("rotor_inertia", 0.0)),
                       model_rotor_inertia=_rotor(params.get("model_rotor_inertia", 0.0)),
                       local_observer=params.get("local_observer"),
                       start_hold=params.get("start_hold"))
    return _with_network_and_sensing(case, params, seed), assumed


def delay_scenario(params: dict, seed: int) -> dict:
    """Kind ``delay``: one delayed closed loop of Chapter 3, scored as ``armlab delay run``."""
    case, assumed = delay_case(params, seed)
    delay = float(params["delay"])
    # the compiled loop where it covers the case (the record says which ran)
    result = run_delay(DelayRunConfig(case, float(params["duration"]), backend="auto")).record
    keep = ("status", "diverged_at_s", "divergence_reason", "max_abs_error_rad",
            "rms_error_rad", "max_abs_error_whole_run_rad", "max_abs_error_per_joint_rad",
            "peak_torque_Nm", "max_prediction_error", "max_abs_error_last_2s_rad",
            "torque_prediction_rms_Nm", "torque_rms_Nm", "wall_s", "status_reason",
            "stop_reason", "max_abs_error_since_arrival_rad",
            "max_abs_error_since_arrival_per_joint_rad", "settling_time_s", "backend",
            "backend_reason")
    out = {k: result.get(k) for k in keep}
    out["assumed_delay_s"] = assumed if assumed is not None else delay
    if result.get("robot_sensing"):
        out["observer_gain_1_s"] = result["robot_sensing"]["observer_gain_1_s"]
    if result.get("peak_torque_Nm"):
        # the worst joint's peak as a share of its effort limit (1: at the limit)
        limits = ArmDynamics(case.arm, case.options).effort_limits
        out["peak_torque_share"] = float(max(abs(p) / lim for p, lim in
                                             zip(result["peak_torque_Nm"], limits)))
    if result.get("network"):
        net = result["network"]
        out["network"] = {k: net.get(k) for k in (
            "lost_packets", "late_packets", "underrun_slots", "stale_reads",
            "offset_error_at_start_s", "offset_error_s", "round_trip_estimate_after_1s_s",
            "round_trip_true_mean_s")}
    return out


def _rotor(value):
    """A rotor inertia parameter as the loop takes it: "auto" or a float."""
    return value if isinstance(value, str) else float(value)


def _with_network_and_sensing(case, params: dict, seed: int):
    """The case with the kind's network (both directions alike) and robot-side
    sensing parameters, when they are on."""
    network = bool(params.get("network", False))
    sensing = float(params.get("encoder_resolution", 0.0)) > 0
    if not (network or sensing):
        return case
    from armlab.diagrams.delay_scenario import config_from_dict, config_to_dict

    data = config_to_dict(case)
    if network:
        jitter = float(params["jitter_width"])
        link = {"latency": float(params["network_latency"]),
                "jitter": "uniform" if jitter > 0 else "none", "jitter_s": jitter,
                "loss": float(params["loss"]), "burst_enter": float(params["burst_enter"]),
                "burst_leave": float(params["burst_leave"])}
        data["timing"]["network"] = {"up": link, "down": dict(link), "seed": seed,
                                     "clock_offset": float(params["clock_offset"]),
                                     "plan": int(params["plan"]),
                                     "plan_along": str(params.get("plan_along", "path"))}
    if sensing:
        data["robot"]["sensing"] = {"resolution": float(params["encoder_resolution"]),
                                    "noise": float(params["encoder_noise"]), "seed": seed,
                                    "observer_bound": bool(params.get("observer_bound",
                                                                      True))}
    return config_from_dict(data)


def _energy_optimize(method: str, params: dict, seed: int, **settings) -> dict:

    options = ModelOptions() if params.get("spring", True) else ModelOptions(spring=None)
    r = run_optimize(OptimizeConfig(method, EnergySetup(options=options), seed, **settings))
    keep = ("method", "B", "energy_J", "nominal_energy_J", "saving_pct", "evaluations",
            "within_bounds", "iterations", "stopped_by", "generations", "kappa", "wall_s")
    out = {k: r.record[k] for k in keep if k in r.record}
    out["status"] = "ok"
    return out


def energy_ga_scenario(params: dict, seed: int) -> dict:
    """Kind ``energy-ga``: one GA run (one population or islands) for one seed."""
    return _energy_optimize("ga-islands" if params["islands"] else "ga", params, seed,
                            generations=params["generations"],
                            population=params["population"])


def energy_es_scenario(params: dict, seed: int) -> dict:
    """Kind ``energy-es``: one ES run for one tuning (gain kappa, dither amplitude a)."""

    es = ESSettings(amplitude=None if params["amplitude"] is None else float(params["amplitude"]),
                    gain=None if params["gain"] is None else float(params["gain"]))
    return _energy_optimize("es", params, seed, es=es)


def workspace_scenario(params: dict, seed: int) -> dict:
    """Kind ``workspace``: volumes for one seed and resolution."""

    r = run_workspace(WorkspaceConfig(params["samples"], seed, params["resolution"]))
    keep = [k for k in r.record if k.startswith(("volume_", "voxels_")) and "half" not in k]
    return {"status": "ok", "resolution_m": r.record["resolution_m"],
            **{k: r.record[k] for k in keep}}


def balsi_scenario(params: dict, seed: int) -> dict:
    """Kind ``balsi``: one BaLSI / baseline run of the two-link arm (seed unused: the
    runs are deterministic)."""

    r = run_balsi(BalsiConfig(params["case"], (params["identifier"],),
                              duration=float(params["duration"]),
                              period=float(params["period"]), alpha=float(params["alpha"]),
                              beta=float(params["beta"])))
    s = r.runs[params["identifier"]].summary
    return {k: v for k, v in s.items() if k != "events"}
