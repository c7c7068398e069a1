"""A delayed loop as a file: :class:`~armlab.diagrams.delay_config.DelayConfig` to and
from YAML or JSON.

A scenario file holds the config's parts as nested mappings, the same names as the
dataclasses' fields::

    design: robust          # the presets ``robot`` and ``remote`` start from
    timing: {delay: 1.0, assumed_delay: 0.9}
    plant: {viscous: 0.5, coulomb: 0.3, saturate: true}
    remote: {model_error: 0.1, correction: {disturbance_rate: 0.5}}
    options: {urdf: my_arm.urdf, tip: tool0}

Every part left out keeps the design's preset (or the part's default), every field
left out keeps the preset's value; ``remote.kind`` (``predictor`` or ``impedance``)
picks the remote side's class, ``adaptive: null`` switches adaptation off. An unknown
key is an error naming it. :func:`dump_scenario` writes the whole config, so a run's
scenario file reproduces it.
"""

from __future__ import annotations

import json
from dataclasses import fields, is_dataclass, replace
from pathlib import Path

from armlab.diagrams.delay_config import DelayConfig
from armlab.diagrams.delay_presets import FLAT
from armlab.diagrams.delay_parts import (
    Adaptation,
    ImpedanceRemote,
    Network,
    PredictorRemote,
)
from armlab.diagrams.delay_robot_side import RobotSensing
from armlab.errors import ArmlabInputError
from armlab.io import read_data_file
from armlab.models.options import ModelOptions

_REMOTES = {"predictor": PredictorRemote, "impedance": ImpedanceRemote}
#: Parts that are None by default: a mapping in the file switches them on.
_OPTIONAL = {"network": Network, "sensing": RobotSensing}


def _plain(value):
    if is_dataclass(value):
        out = {f.name: _plain(getattr(value, f.name)) for f in fields(value)}
        kind = getattr(type(value), "kind", None)
        if isinstance(kind, str):
            out = {"kind": kind, **out}
        return out
    if isinstance(value, (tuple, list)):
        return [_plain(v) for v in value]
    if isinstance(value, Path):
        return str(value)
    return value


def config_to_dict(config: DelayConfig) -> dict:
    """The config as nested plain data (every field)."""
    return _plain(config)


def _merge(where: str, base, data):
    """``base`` (a dataclass value) with the fields of mapping ``data`` replaced."""
    if not isinstance(data, dict):
        raise ArmlabInputError(f"scenario {where} must be a mapping, got {data!r}")
    names = {f.name: f for f in fields(base)}
    tag = getattr(type(base), "kind", None) if "kind" not in names else None
    unknown = sorted(set(data) - set(names) - ({"kind"} if tag else set()))
    if unknown:
        raise ArmlabInputError(f"unknown scenario key {where}.{unknown[0]!r}; it takes "
                               f"{', '.join(sorted(names))}")
    changes = {}
    for key, value in data.items():
        if key == "kind" and tag:
            continue
        current = getattr(base, key)
        if current is None and key in _OPTIONAL and isinstance(value, dict):
            current = _OPTIONAL[key]()
        if is_dataclass(current) and isinstance(value, dict):
            changes[key] = _merge(f"{where}.{key}", current, value)
        elif isinstance(value, list):
            changes[key] = tuple(value)
        else:
            changes[key] = value
    return replace(base, **changes)


def _options(data) -> ModelOptions:
    if data is None:
        return ModelOptions()
    data = dict(data)
    spring = data.pop("spring", "default")
    opts = _merge("options", ModelOptions(), data)
    if spring is None:
        return opts.with_(spring=None)
    if isinstance(spring, dict):
        return opts.with_(spring=_merge("options.spring", opts.spring, spring))
    return opts


def _remote(preset, data):
    if data is None:
        return preset
    kind = data.get("kind", preset.kind) if isinstance(data, dict) else preset.kind
    if kind not in _REMOTES:
        raise ArmlabInputError(f"unknown scenario remote.kind {kind!r}; choose from "
                               f"{', '.join(_REMOTES)}")
    base = preset if kind == preset.kind else _REMOTES[kind]()
    return _merge("remote", base, data)


def config_from_dict(data: dict) -> DelayConfig:
    """The config of nested plain data (module docstring)."""
    if not isinstance(data, dict):
        raise ArmlabInputError(f"a scenario must be a mapping, got {type(data).__name__}")
    allowed = {f.name for f in fields(DelayConfig)}
    unknown = sorted(set(data) - allowed)
    if unknown:
        raise ArmlabInputError(f"unknown scenario key {unknown[0]!r}; it takes "
                               f"{', '.join(sorted(allowed))}")
    timing = data.get("timing") or {}
    if not isinstance(timing, dict) or "delay" not in timing:
        raise ArmlabInputError("a scenario needs timing.delay (the input delay D, s)")
    base = DelayConfig.of(timing["delay"], design=data.get("design", "seed"),
                          arm=data.get("arm", "right"), options=_options(data.get("options")))
    parts = {"timing": _merge("timing", base.timing, timing)}
    for key in ("plant", "sensor", "robot", "start"):
        if data.get(key) is not None:
            parts[key] = _merge(key, getattr(base, key), data[key])
    parts["remote"] = _remote(base.remote, data.get("remote"))
    if "adaptive" in data:
        ad = data["adaptive"]
        parts["adaptive"] = None if ad is None else _merge("adaptive", Adaptation(), ad)
    return base.replace(**parts)


#: Where each flat name (:data:`~armlab.diagrams.delay_settings.FLAT`) lives in a
#: scenario (``friction``, ``adaptive`` and ``options`` are handled apart).
FLAT_PATHS = {name: path for name, (_, path) in FLAT.items() if path is not None}


def set_path(data: dict, dotted: str, value) -> None:
    """``data`` with ``value`` at the dotted path, the mappings on the way made as needed."""
    *parents, leaf = dotted.split(".")
    for key in parents:
        if not isinstance(data.get(key), dict):
            data[key] = {}
        data = data[key]
    data[leaf] = value


def with_overrides(data: dict, flat: dict, options=None) -> dict:
    """Scenario data with flat-named values (the flags given) set in their places;
    ``options`` (a ModelOptions) replaces the file's arm model."""
    data = json.loads(json.dumps(data or {}))  # a deep copy of plain data
    if flat.get("design") is not None and flat["design"] != data.get("design", "seed") \
            and ("robot" in data or "remote" in data):
        raise ArmlabInputError(
            f"--design {flat['design']} cannot change the design of a scenario that sets "
            "its robot and remote parts (a design is their preset); edit the file's "
            "design, or leave those parts out of it")
    for name, value in flat.items():
        if name == "friction":
            set_path(data, "plant.viscous", value[0])
            set_path(data, "plant.coulomb", value[1])
        elif name == "adaptive":
            if value == "none":
                data["adaptive"] = None
            else:
                set_path(data, "adaptive.kind", value)
        else:
            set_path(data, FLAT_PATHS[name], list(value) if isinstance(value, tuple) else value)
    if options is not None:
        data["options"] = _plain(options)
    return data


def read_scenario(path: str | Path) -> dict:
    """The plain data of a scenario file (``.yaml``, ``.yml`` or ``.json``)."""
    return read_data_file(path, "scenario file", suffixes=(".yaml", ".yml", ".json"))


def scenario_config(data: dict, where: str) -> DelayConfig:
    """:func:`config_from_dict` with problems naming ``where`` (the file)."""
    try:
        return config_from_dict(data)
    except (ArmlabInputError, TypeError) as exc:
        raise ArmlabInputError(f"scenario file {where!r}: {exc}") from None


def load_scenario(path: str | Path) -> DelayConfig:
    """The config of a scenario file; problems are one line naming the file."""
    return scenario_config(read_scenario(path), str(path))


def dump_scenario(config: DelayConfig, path: str | Path) -> Path:
    """Write the whole config as a scenario file (YAML; JSON for ``.json``), atomically."""
    from armlab.io import atomic_write_text

    path = Path(path)
    data = config_to_dict(config)
    if path.suffix.lower() == ".json":
        return atomic_write_text(path, json.dumps(data, indent=2, sort_keys=True) + "\n")
    import yaml

    return atomic_write_text(path, yaml.safe_dump(data, sort_keys=False))


__all__ = ["FLAT_PATHS", "config_from_dict", "set_path", "config_to_dict", "dump_scenario",
           "load_scenario", "read_scenario", "scenario_config", "with_overrides"]
