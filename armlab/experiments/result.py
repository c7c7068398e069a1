"""The one base of every experiment result: a JSON record, ``to_json`` and its atomic
write.

A result is a dataclass with a ``record`` (the JSON-ready dict its command prints with
``--json``; keys documented with each command in the docs) and, where the experiment
has artefacts, a ``write(folder)`` of its own that ends in :meth:`Result.write_json`.
A result whose JSON is more than its record overrides :meth:`Result.to_json`.
"""

from __future__ import annotations

from pathlib import Path

from armlab.io import atomic_savefig, write_result_json


class Result:
    """Mixin for result dataclasses with a ``record`` dict."""

    record: dict

    @property
    def method(self) -> str:
        """The method that produced it (the record's ``method``)."""
        return self.record["method"]

    def to_json(self) -> dict:
        """The record (what the command prints with ``--json``)."""
        return dict(self.record)

    def write_with_figures(self, out: str | Path, stem: str, figures: dict,
                           dpi: int = 100) -> dict:
        """Each figure as ``<stem>_<name>.png`` and the record as ``<stem>.json`` (with
        the file names under ``files``) into folder ``out``, atomically; the file names
        by role."""
        out = Path(out)
        files = {}
        for name, fig in figures.items():
            atomic_savefig(fig, out / f"{stem}_{name}.png", dpi=dpi)
            files[name] = f"{stem}_{name}.png"
        files["json"] = f"{stem}.json"
        self.record["files"] = files
        write_result_json(out / f"{stem}.json", self.record)
        return files

    def write_json(self, path: str | Path) -> Path:
        """:meth:`to_json` to ``path`` atomically, timings apart in
        ``<stem>.timing.json`` (:func:`armlab.io.write_result_json`)."""
        return write_result_json(path, self.to_json())
