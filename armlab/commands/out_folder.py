"""Which run an ``--out`` folder holds: a second, different run of a command does not
overwrite the first one's files unless asked to.

Every command that writes into ``--out`` records its settings (the parsed flags, without
those that do not change its results: ``--out``, ``--json``, ``--html``, ``--workers``,
``--overwrite``) in ``<out>/.armlab/<command>.json`` once it has finished. The same
command run again with the same settings replaces its files (a rerun); one with other
settings is refused before any work, naming what the folder holds, unless
``--overwrite`` is given. Commands that resume (``sweep``, ``reproduce``) keep their
own rules.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from armlab.errors import ArmlabInputError

#: Settings that say where or how a run writes or prints, not what it computes.
NEUTRAL = {"out", "json", "html", "workers", "overwrite", "no_progress", "keeps_finished"}


def add_overwrite_flags(parser: argparse.ArgumentParser) -> None:
    """``--overwrite`` on every (sub)command parser that has ``--out``."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                add_overwrite_flags(sub)
    if "--out" in parser._option_string_actions and \
            "--overwrite" not in parser._option_string_actions:
        parser.add_argument("--overwrite", action="store_true",
                            help="replace the results of a different run of this command "
                                 "in --out (a rerun with the same settings replaces its "
                                 "own without it)")


def _settings(args) -> dict:
    """The parsed settings that decide the results (order and spelling of the flags
    do not matter)."""
    out = {}
    for key, value in sorted(vars(args).items()):
        if key in NEUTRAL or callable(value):
            continue
        out[key] = value if isinstance(value, (str, int, float, bool, type(None))) \
            else repr(value)
    return out


def _command(parser, argv) -> list[str]:
    path = []
    for tok in argv:
        subs = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
        if subs and tok in subs[0].choices:
            path.append(tok)
            parser = subs[0].choices[tok]
    return path


def claim(parser, args, argv) -> tuple[Path, dict] | None:
    """Check that ``args.out`` may take this run (module docstring); returns where to
    record it once it has finished, or None when the command keeps no record."""
    out = getattr(args, "out", None)
    if out is None or getattr(args, "keeps_finished", False):
        return None
    command = _command(parser, argv)
    settings = _settings(args)
    record = Path(out) / ".armlab" / f"{'-'.join(command) or 'armlab'}.json"
    try:
        held = json.loads(record.read_text())["settings"]
    except (OSError, ValueError, KeyError, TypeError):
        return record, settings
    if held != settings and not getattr(args, "overwrite", False):
        changed = sorted(k for k in set(held) | set(settings) if held.get(k) != settings.get(k))
        shown = ", ".join(f"{k} {held.get(k)!r}" for k in changed[:3]) or "other settings"
        raise ArmlabInputError(
            f"--out {str(out)!r} holds the results of another `armlab {' '.join(command)}` "
            f"({shown}); give --overwrite to replace them, or another --out")
    return record, settings


def record_run(claimed) -> None:
    """Record the finished run in its folder (see :func:`claim`)."""
    if claimed is None:
        return
    from armlab.io import atomic_write_json

    record, settings = claimed
    if record.parent.parent.is_dir():
        atomic_write_json(record, {"settings": settings})
