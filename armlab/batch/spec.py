"""Sweep specification files (TOML or YAML) and the scenarios they expand to.

A spec names an experiment ``kind``, shared ``params``, a ``grid`` whose keys are
expanded as a cartesian product (``seed`` may be one of them) and/or an explicit list
of ``scenarios``::

    name = "delay-sweep"
    kind = "delay"
    seed = 0
    [params]
    predictor = "rollout"
    [grid]
    delay = [0.8, 0.9, 1.0]
    seed = [0, 1]

Each scenario is identified by a hash of its canonical JSON (kind, params, seed), so
its result file name depends on what it is, never on when or where it ran.
"""

from __future__ import annotations

import hashlib
import itertools
import json
from dataclasses import dataclass
from pathlib import Path

from armlab.batch.kinds import check_params, get_kind
from armlab.errors import ArmlabInputError
from armlab.io import read_data_file

TOP_KEYS = {"name", "kind", "seed", "params", "grid", "scenarios"}
SCENARIO_KEYS = {"kind", "seed", "params"}


@dataclass(frozen=True)
class Scenario:
    kind: str
    params: dict
    seed: int

    def as_dict(self) -> dict:
        return {"kind": self.kind, "params": dict(sorted(self.params.items())), "seed": self.seed}

    @property
    def id(self) -> str:
        canonical = json.dumps(self.as_dict(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(canonical.encode()).hexdigest()[:16]


@dataclass(frozen=True)
class Sweep:
    name: str
    scenarios: tuple

    def as_dict(self) -> dict:
        return {"name": self.name,
                "scenarios": [dict(id=s.id, **s.as_dict()) for s in self.scenarios]}


def _seed(value, where: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise ArmlabInputError(f"{where} must be an integer >= 0, got {value!r}")
    return value


BUILTIN_SPECS = Path(__file__).resolve().parent / "specs"


def builtin_specs() -> list[str]:
    """Names of the sweeps shipped with armlab (``armlab sweep NAME`` runs one)."""
    return sorted(p.stem for p in BUILTIN_SPECS.glob("*.toml"))


def resolve_spec(spec: str | Path) -> Path:
    """A spec file path, or the shipped spec of that name."""
    path = Path(spec)
    if not path.exists() and (BUILTIN_SPECS / f"{spec}.toml").exists():
        return BUILTIN_SPECS / f"{spec}.toml"
    return path


def _spec_hint(name: str) -> str:
    """What a missing spec may have meant: the closest shipped names, else all of them."""
    import difflib

    names = builtin_specs()
    close = difflib.get_close_matches(Path(name).stem, names, n=3, cutoff=0.6)
    if close:
        return "; did you mean " + " or ".join(repr(c) for c in close) + "?"
    return "; shipped sweeps: " + ", ".join(names)


def load_sweep(path: str | Path) -> Sweep:
    """Read and check a spec file (or a shipped spec by name); problems are one line."""
    path = resolve_spec(path)
    data = read_data_file(path, "spec file", _spec_hint(str(path)),
                          suffixes=(".toml", ".yaml", ".yml"))
    return sweep_from_dict(data, default_name=path.stem)


def sweep_from_dict(data, default_name: str = "sweep") -> Sweep:
    if not isinstance(data, dict):
        raise ArmlabInputError("a spec must be a table of keys (kind, params, grid, ...)")
    unknown = sorted(set(data) - TOP_KEYS)
    if unknown:
        raise ArmlabInputError(
            f"unknown key {unknown[0]!r} in spec: expected {', '.join(sorted(TOP_KEYS))}")
    name = data.get("name", default_name)
    if not isinstance(name, str) or not name:
        raise ArmlabInputError(f"name must be a non-empty string, got {name!r}")
    kind = data.get("kind")
    seed = _seed(data.get("seed", 0), "seed")
    base = data.get("params", {})
    if not isinstance(base, dict):
        raise ArmlabInputError(f"params must be a table, got {base!r}")
    scenarios = []
    grid = data.get("grid")
    if grid is not None:
        if kind is None:
            raise ArmlabInputError("a grid needs a top-level kind")
        get_kind(kind)
        if not isinstance(grid, dict) or not grid:
            raise ArmlabInputError("grid must be a non-empty table of lists")
        keys = list(grid)
        for key in keys:
            values = grid[key]
            if not isinstance(values, list):
                raise ArmlabInputError(f"grid.{key} must be a list of values, got {values!r}")
            if not values:
                raise ArmlabInputError(f"grid.{key} is empty")
        for combo in itertools.product(*(grid[k] for k in keys)):
            params = dict(base)
            s = seed
            for key, value in zip(keys, combo):
                if key == "seed":
                    s = _seed(value, "grid.seed")
                else:
                    params[key] = value
            scenarios.append(Scenario(kind, check_params(kind, params, "grid"), s))
    for i, entry in enumerate(data.get("scenarios", []) or []):
        where = f"scenarios[{i}]"
        if not isinstance(entry, dict):
            raise ArmlabInputError(f"{where} must be a table, got {entry!r}")
        bad = sorted(set(entry) - SCENARIO_KEYS)
        if bad:
            raise ArmlabInputError(f"unknown key {bad[0]!r} in {where}: expected kind, seed, params")
        k = entry.get("kind", kind)
        if k is None:
            raise ArmlabInputError(f"{where} has no kind")
        params = dict(base) if k == kind else {}
        params.update(entry.get("params", {}))
        scenarios.append(Scenario(k, check_params(k, params, f"{where}.params"),
                                  _seed(entry.get("seed", seed), f"{where}.seed")))
    if not scenarios:
        raise ArmlabInputError("the spec has no scenarios: give a grid or a scenarios list")
    ids = [s.id for s in scenarios]
    if len(set(ids)) != len(ids):
        dup = next(s for s in scenarios if ids.count(s.id) > 1)
        raise ArmlabInputError(f"scenario listed twice: {dup.as_dict()}")
    return Sweep(name, tuple(scenarios))
