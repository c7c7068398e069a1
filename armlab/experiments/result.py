"""The one base of every experiment result: a JSON record, ``to_json`` and its atomic
write.

A result is a dataclass with a ``record`` (the JSON-ready dict its command prints with
``--json``; keys documented with each command in the docs) and, where the experiment
has artefacts, a ``write(folder)`` of its own that ends in :meth:`Result.write_json`.
A result whose JSON is more than its record overrides :meth:`Result.to_json`.
"""

from __future__ import annotations

from pathlib import Path

from armlab.io import write_result_json


class Result:
    """Mixin for result dataclasses with a ``record`` dict."""

    record: dict

    def to_json(self) -> dict:
        """The record (what the command prints with ``--json``)."""
        return dict(self.record)

    def write_json(self, path: str | Path) -> Path:
        """:meth:`to_json` to ``path`` atomically, timings apart in
        ``<stem>.timing.json`` (:func:`armlab.io.write_result_json`)."""
        return write_result_json(path, self.to_json())
