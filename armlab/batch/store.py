"""Result files of a sweep: one JSON per scenario, a timing file beside it, a merged CSV.

Layout under ``--out``::

    sweep.json                 the expanded spec (scenario ids, kinds, params, seeds)
    scenarios/<id>.json        {"scenario": ..., "result": ...}: deterministic bytes
    timing/<id>.json           wall times, kept apart so results compare byte for byte
    table.csv                  one row per scenario, in spec order, scalar fields only

Every file is written atomically, so a run interrupted at any moment leaves only
complete files, and a rerun skips the scenarios already stored.
"""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path

from armlab.io import atomic_write_json, atomic_write_text


class ResultStore:
    def __init__(self, out_dir: str | Path):
        self.root = Path(out_dir)

    def path(self, scenario) -> Path:
        return self.root / "scenarios" / f"{scenario.id}.json"

    def load(self, scenario) -> dict | None:
        """The stored record of ``scenario``, or None if absent or unreadable."""
        try:
            record = json.loads(self.path(scenario).read_text())
        except (OSError, ValueError):
            return None
        if record.get("scenario") != scenario.as_dict():
            return None
        return record

    def done(self, scenario) -> bool:
        record = self.load(scenario)
        return record is not None and record["result"].get("status") != "error"

    def save(self, scenario, result: dict, timing: dict) -> None:
        atomic_write_json(self.root / "timing" / f"{scenario.id}.json", timing)
        atomic_write_json(self.path(scenario), {"scenario": scenario.as_dict(), "result": result})

    def copy_from(self, other: "ResultStore", scenario) -> bool:
        """Store ``other``'s completed record of ``scenario`` (the same kind, params and
        seed, so the same result: a scenario's result depends on nothing else) with its
        timing; False if ``other`` has none."""
        record = other.load(scenario)
        if record is None or record["result"].get("status") == "error":
            return False
        try:
            timing = json.loads((other.root / "timing" / f"{scenario.id}.json").read_text())
        except (OSError, ValueError):
            timing = {}
        self.save(scenario, record["result"], timing)
        return True

    def write_index(self, sweep) -> None:
        atomic_write_json(self.root / "sweep.json", sweep.as_dict())

    def write_table(self, sweep) -> Path:
        rows = []
        for s in sweep.scenarios:
            record = self.load(s)
            row = {"id": s.id, "kind": s.kind, "seed": s.seed}
            row.update({f"param.{k}": v for k, v in sorted(s.params.items())})
            if record is None:
                row["status"] = "missing"
            else:
                row.update(_flatten(record["result"]))
            rows.append(row)
        columns = []
        for row in rows:
            columns.extend(k for k in row if k not in columns)
        buf = io.StringIO()
        writer = csv.DictWriter(buf, fieldnames=columns, lineterminator="\n")
        writer.writeheader()
        for row in rows:
            writer.writerow({k: _cell(row.get(k)) for k in columns})
        return atomic_write_text(self.root / "table.csv", buf.getvalue())


def _flatten(d: dict, prefix: str = "") -> dict:
    out = {}
    for key, value in d.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(_flatten(value, f"{name}."))
        elif isinstance(value, (str, int, float, bool)) or value is None:
            out[name] = value
        elif isinstance(value, list) and len(value) <= 16 and all(
                isinstance(x, (int, float)) for x in value):
            out[name] = json.dumps(value)
    return out


def _cell(value):
    if value is None:
        return ""
    if isinstance(value, float):
        return repr(value)
    return value
