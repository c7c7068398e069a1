"""Batch entry points of the experiment kinds (see :mod:`armlab.batch.kinds`).

Each takes the checked parameters and the scenario's seed and returns a JSON-ready
dict with a ``status``. They build their own Drake objects, so they run in any worker.
"""

from __future__ import annotations

import contextlib
import io
import json

from armlab.errors import ArmlabInputError


def run_cli_json(argv: list[str]) -> dict:
    """Run ``armlab ARGV --json`` in this process and return its JSON object."""
    from armlab.cli import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(list(argv) + ["--json"])
    if code != 0:
        raise ArmlabInputError(err.getvalue().strip().splitlines()[-1] if err.getvalue()
                               else f"armlab {' '.join(argv)} exited with {code}")
    return json.loads(out.getvalue())


def delay_scenario(params: dict, seed: int) -> dict:
    """Kind ``delay``: one delayed closed loop of Chapter 3, scored as ``armlab delay run``."""
    from armlab.diagrams.delay import delay_steps
    from armlab.diagrams.delay_study import run_case

    period = float(params["period"])
    delay = float(params["delay"])
    delay_steps("delay", delay, period)
    assumed = None
    if params["assumed_delay_factor"] != 1.0:
        # the assumed delay must also be whole periods: take the nearest, and say so
        assumed = round(params["assumed_delay_factor"] * delay / period) * period
    result, _, _ = run_case(
        delay, params["predictor"], float(params["duration"]), period=period,
        model_error=float(params["model_error"]), payload_kg=float(params["payload_kg"]),
        assumed_delay=assumed, noise=float(params["noise"]), seed=seed,
        predictor_method=params["method"] or None)
    keep = ("status", "diverged_at_s", "divergence_reason", "max_abs_error_rad",
            "rms_error_rad", "max_abs_error_whole_run_rad", "peak_torque_Nm",
            "max_prediction_error", "wall_s")
    out = {k: result.get(k) for k in keep}
    out["assumed_delay_s"] = assumed if assumed is not None else delay
    return out


def _energy_optimize(method: str, params: dict, seed: int, extra: list[str]) -> dict:
    argv = ["energy", "optimize", "--method", method, "--seed", str(seed)] + extra
    if not params.get("spring", True):
        argv.append("--no-spring")
    r = run_cli_json(argv)
    keep = ("method", "B", "energy_J", "nominal_energy_J", "saving_pct", "evaluations",
            "within_bounds", "iterations", "stopped_by", "generations", "kappa", "wall_s")
    out = {k: r[k] for k in keep if k in r}
    out["status"] = "ok"
    return out


def energy_ga_scenario(params: dict, seed: int) -> dict:
    """Kind ``energy-ga``: one GA run (one population or islands) for one seed."""
    extra = ["--generations", str(params["generations"]), "--population",
             str(params["population"])]
    return _energy_optimize("ga-islands" if params["islands"] else "ga", params, seed, extra)


def energy_es_scenario(params: dict, seed: int) -> dict:
    """Kind ``energy-es``: one ES run for one tuning (gain kappa, dither amplitude a)."""
    extra = []
    if params["amplitude"] is not None:
        extra += ["--es-amplitude", repr(float(params["amplitude"]))]
    if params["gain"] is not None:
        extra += ["--es-gain", repr(float(params["gain"]))]
    return _energy_optimize("es", params, seed, extra)
