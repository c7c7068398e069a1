"""Experiment kinds a scenario can name, with their parameter schemas.

A kind maps checked parameters and a seed to a JSON-ready result dict. Its ``run`` is
given as ``"module:function"`` and imported only when a scenario of that kind runs, so
listing the kinds costs nothing. Parameters are checked *before* anything runs: an
unknown kind or key, a wrong type or a value out of range is an
:class:`~armlab.errors.ArmlabInputError` naming it.
"""

from __future__ import annotations

import importlib
import math
from dataclasses import dataclass, field
from typing import Any, Callable

from armlab.errors import ArmlabInputError


@dataclass(frozen=True)
class Param:
    """One parameter: accepted Python types, default, and an optional range check.

    ``check(value)`` returns None when the value is acceptable, or a phrase saying
    what it must be (e.g. ``"must be > 0"``).
    """

    types: tuple
    default: Any
    check: Callable[[Any], str | None] | None = None
    help: str = ""


@dataclass(frozen=True)
class Kind:
    name: str
    run: str                      # "module:function", called as fn(params, seed)
    params: dict = field(default_factory=dict)
    help: str = ""
    timing_keys: tuple = ("wall_s",)  # result keys that are timings, stored apart

    def function(self) -> Callable:
        module, _, func = self.run.partition(":")
        return getattr(importlib.import_module(module), func)


def positive(v):
    return None if v > 0 and math.isfinite(v) else "must be a positive finite number"


def at_least(lo):
    return lambda v: None if v >= lo else f"must be >= {lo}"


def one_of(*choices):
    return lambda v: None if v in choices else f"must be one of {', '.join(map(repr, choices))}"


KINDS: dict[str, Kind] = {}


def register_kind(kind: Kind) -> Kind:
    KINDS[kind.name] = kind
    return kind


register_kind(Kind(
    name="workspace",
    run="armlab.batch.experiments:workspace_scenario",
    help="workspace volumes of both arms",
    params={
        "samples": Param((int,), 100_000, at_least(1), "random configurations per arm"),
        "resolution": Param((int, float), 0.05, positive, "voxel side, m"),
    },
))


register_kind(Kind(
    name="balsi",
    run="armlab.batch.experiments:balsi_scenario",
    help="one BaLSI / baseline run of the two-link arm (Chapter 4)",
    timing_keys=("wall_s", "realtime_factor", "build_s", "update_ms"),
    params={
        "case": Param((str,), "regulation", one_of("regulation", "tracking")),
        "identifier": Param((str,), "balsi", one_of("balsi", "none", "slotine-li")),
        "duration": Param((int, float), 20.0, positive, "simulated seconds"),
        "period": Param((int, float), 5.0, positive, "T of (4.8), s"),
        "alpha": Param((int, float), 1.0, positive, "backstepping gain"),
        "beta": Param((int, float), 1.0, positive, "backstepping gain"),
    },
))


def _optional_positive(v):
    return None if v is None else positive(v)


def _optional_at_least_0(v):
    return None if v is None or v >= 0 else "must be >= 0"


def _rotor(v):
    """A rotor inertia setting: "auto" or a number >= 0 (kg m^2)."""
    if isinstance(v, str):
        return None if v == "auto" else "must be 'auto' or a number >= 0"
    return at_least(0)(v)


register_kind(Kind(
    name="delay",
    run="armlab.batch.experiments:delay_scenario",
    help="one delayed closed loop of the 7-DOF arm (Chapter 3)",
    timing_keys=("wall_s",),
    params={
        "delay": Param((int, float), 1.0, at_least(0), "true input delay D, s"),
        "predictor": Param((str,), "rollout", one_of("none", "rollout", "integral")),
        "duration": Param((int, float), 6.0, positive, "simulated seconds"),
        "period": Param((int, float), 0.01, positive, "control period Ts, s"),
        "model_error": Param((int, float), 0.0, lambda v: None if v > -1 else "must be > -1",
                             "relative error of the model's link masses"),
        "payload_kg": Param((int, float), 0.0, at_least(0), "unmodelled payload, kg"),
        "assumed_delay_factor": Param((int, float), 1.0, positive, "D^ / D"),
        "noise": Param((int, float), 0.0, at_least(0), "joint-angle noise std, rad"),
        "method": Param((str,), "", one_of("", "heun2", "heun", "midpoint", "rk4", "euler",
                                            "symplectic_euler"), "predictor integration"),
        "design": Param((str,), "seed", one_of("seed", "robust", "impedance"),
                        "the loop's design"),
        "robot_model_error": Param((int, float), 0.0,
                                   lambda v: None if v > -1 else "must be > -1",
                                   "relative error of the robot-side model's link masses"),
        "friction_viscous": Param((int, float), 0.0, at_least(0),
                                  "plant's viscous joint friction, N m s/rad"),
        "friction_coulomb": Param((int, float), 0.0, at_least(0),
                                  "plant's Coulomb joint friction, N m"),
        "saturate": Param((bool,), False, None, "clamp torques at the effort limits"),
        "quantize": Param((int, float), 0.0, at_least(0), "encoder resolution, rad"),
        "output_delay": Param((int, float), 0.0, at_least(0), "sensor delay D_o, s"),
        "adaptive": Param((str,), "none", one_of("none", "balsi", "exact"),
                          "the remote model from BaLSI"),
        "network": Param((bool,), False, None,
                         "packets between the sides (delay: the playout delay)"),
        "network_latency": Param((int, float), 0.0, at_least(0),
                                 "the network's one-way base delay, s"),
        "jitter_width": Param((int, float), 0.0, at_least(0),
                              "uniform jitter on top of the latency, s"),
        "loss": Param((int, float), 0.0, lambda v: None if 0 <= v < 1 else "must be in [0, 1)",
                      "Bernoulli packet loss"),
        "burst_enter": Param((int, float), 0.0, lambda v: None if 0 <= v < 1
                             else "must be in [0, 1)", "Gilbert-Elliott p_gb"),
        "burst_leave": Param((int, float), 1.0, lambda v: None if 0 < v <= 1
                             else "must be in (0, 1]", "Gilbert-Elliott p_bg"),
        "clock_offset": Param((int, float), 0.0, None, "the robot clock's offset, s"),
        "plan": Param((int,), 1, at_least(1), "slots each command packet covers"),
        "plan_along": Param((str,), "path", lambda v: None if v in ("path", "hold")
                            else "must be 'path' or 'hold'",
                            "what a packet plans for the later slots it covers"),
        "rotor_inertia": Param((int, float, str), 0.0, _rotor,
                               "reflected rotor inertia of every joint, kg m^2, or 'auto'"),
        "model_rotor_inertia": Param((int, float, str), 0.0, _rotor,
                                     "the rotor inertia the robot-side model (and the "
                                     "remote's view of the arm behind it) carries"),
        "local_observer": Param((int, float, type(None)), None, _optional_at_least_0,
                                "K_I of the robot's momentum observer, 1/s (None: the "
                                "design's)"),
        "observer_bound": Param((bool,), True, None,
                                "bound K_I per joint by the encoders' noise"),
        "start_hold": Param((int, float, type(None)), None, _optional_at_least_0,
                            "the path's start hold, s (None: auto)"),
        "encoder_resolution": Param((int, float), 0.0, at_least(0),
                                    "robot-side encoder resolution, rad (0: the robot "
                                    "side reads the plant's state)"),
        "encoder_noise": Param((int, float), 0.0, at_least(0),
                               "robot-side encoder noise std, rad"),
    },
))
register_kind(Kind(
    name="energy-ga",
    run="armlab.batch.experiments:energy_ga_scenario",
    help="one genetic-algorithm run of the energy problem (Chapter 2)",
    params={
        "generations": Param((int,), 400, at_least(1)),
        "population": Param((int,), 200, at_least(2)),
        "islands": Param((bool,), False),
        "spring": Param((bool,), True),
    },
))
register_kind(Kind(
    name="energy-es",
    run="armlab.batch.experiments:energy_es_scenario",
    help="one extremum-seeking run of the energy problem (Chapter 2)",
    params={
        "gain": Param((int, float, type(None)), None, _optional_positive,
                      "kappa (default: derived from the averaged-loop limit)"),
        "amplitude": Param((int, float, type(None)), None, _optional_positive,
                           "dither amplitude a in ln B (default: the documented design)"),
        "spring": Param((bool,), True),
    },
))


def get_kind(name) -> Kind:
    if not isinstance(name, str) or name not in KINDS:
        raise ArmlabInputError(
            f"unknown experiment kind {name!r}: expected one of {', '.join(sorted(KINDS))}")
    return KINDS[name]


def check_params(kind_name: str, params: dict, where: str = "params") -> dict:
    """``params`` completed with defaults, or an error naming the bad key or value."""
    kind = get_kind(kind_name)
    if not isinstance(params, dict):
        raise ArmlabInputError(f"{where} must be a table of parameters, got {params!r}")
    unknown = sorted(set(params) - set(kind.params))
    if unknown:
        raise ArmlabInputError(
            f"unknown key {unknown[0]!r} in {where} for kind {kind_name!r}: expected "
            f"{', '.join(sorted(kind.params)) or 'no parameters'}")
    out = {}
    for key, spec in kind.params.items():
        value = params.get(key, spec.default)
        # bool is an int in Python: never accept it for a number, nor a number for a bool
        bad_type = not isinstance(value, spec.types) or (
            isinstance(value, bool) and bool not in spec.types)
        if bad_type:
            names = " or ".join(t.__name__ for t in spec.types)
            raise ArmlabInputError(f"{where}.{key} must be {names}, got {value!r}")
        if isinstance(value, float) and not math.isfinite(value):
            raise ArmlabInputError(f"{where}.{key} must be finite, got {value!r}")
        if spec.check is not None:
            why = spec.check(value)
            if why:
                raise ArmlabInputError(f"{where}.{key} {why}, got {value!r}")
        out[key] = value
    return out
