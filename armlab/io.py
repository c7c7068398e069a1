"""Atomic result files: a result is either complete on disk or absent.

Every writer goes to a temporary file in the destination folder and renames it into
place with ``os.replace`` (atomic on POSIX), so an interrupted run (Ctrl-C, crash)
never leaves a half-written file under ``--out``. A command's files form one result:
inside :func:`result_set` every file a write creates is recorded, and an interrupt
removes them again, so Ctrl-C between two files of one result leaves none of its new
files (a file that existed before is replaced whole, never half-written).
"""

from __future__ import annotations

import io
import json
import os
import tempfile
from contextlib import contextmanager
from pathlib import Path

#: files created inside the innermost :func:`result_set`, or None outside one
_created: list[Path] | None = None


@contextmanager
def result_set():
    """Group the files written inside into one result: on KeyboardInterrupt every file
    the block created (that did not exist before) is removed, then the interrupt goes
    on. Commands that keep what they finished (sweeps, reproduce) catch the interrupt
    inside the block, so nothing of theirs is removed."""
    global _created
    outer, _created = _created, []
    try:
        yield
    except KeyboardInterrupt:
        for path in reversed(_created):
            try:
                path.unlink()
            except FileNotFoundError:
                pass
        raise
    finally:
        created, _created = _created, outer
        if outer is not None:
            outer.extend(created)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def atomic_write_bytes(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically; returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    new = not path.exists()
    try:
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp creates 0600; results are shared
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
        if new and _created is not None:
            _created.append(path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
    return path


def atomic_write_text(path: str | Path, text: str) -> Path:
    return atomic_write_bytes(path, text.encode())


def atomic_write_json(path: str | Path, obj) -> Path:
    """JSON with sorted keys and a final newline: same data, same bytes."""
    return atomic_write_text(path, json.dumps(obj, indent=2, sort_keys=True) + "\n")


def atomic_savefig(fig, path: str | Path, close: bool = True, **kwargs) -> Path:
    """Save a matplotlib figure as PNG atomically (metadata stripped for determinism).

    The figure is closed afterwards unless ``close=False``: pyplot keeps every open
    figure alive, and batch runs draw hundreds.
    """
    buf = io.BytesIO()
    fig.savefig(buf, format="png", metadata={"Software": None}, **kwargs)
    if close:
        import matplotlib.pyplot as plt

        plt.close(fig)
    return atomic_write_bytes(path, buf.getvalue())


def atomic_save_npz(path: str | Path, **arrays) -> Path:
    import numpy as np

    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays)
    return atomic_write_bytes(path, buf.getvalue())


#: Result keys that describe the execution (wall-clock measurements, worker counts),
#: not the result: kept out of result files so that they compare byte for byte.
TIMING_KEYS = frozenset({"wall_s", "realtime_factor", "build_s", "update_ms",
                         "build_and_run_wall_s", "workers"})


def _is_timing(key: str) -> bool:
    return key in TIMING_KEYS or key.endswith("_wall_s")


def split_timing(obj, prefix: str = ""):
    """(results, timings): ``obj`` without its timing keys, and those keys by dotted path.

    Same seed, same bytes: a result file must not change with the machine's load, so
    every writer of results passes them through here and stores the timings apart.
    """
    if not isinstance(obj, dict):
        return obj, {}
    kept, timing = {}, {}
    for key, value in obj.items():
        path = f"{prefix}{key}"
        if _is_timing(key):
            timing[path] = value
        elif isinstance(value, dict):
            kept[key], sub = split_timing(value, f"{path}.")
            timing.update(sub)
        elif isinstance(value, list) and any(isinstance(v, dict) for v in value):
            kept[key] = []
            for i, item in enumerate(value):
                k, sub = split_timing(item, f"{path}[{i}].")
                kept[key].append(k)
                timing.update(sub)
        else:
            kept[key] = value
    return kept, timing


def write_result_json(path: str | Path, result: dict) -> Path:
    """``result`` without timings to ``path`` and its timings to ``<stem>.timing.json``."""
    path = Path(path)
    kept, timing = split_timing(result)
    if timing:
        atomic_write_json(path.with_name(f"{path.stem}.timing.json"), timing)
    return atomic_write_json(path, kept)


def finite_or_none(obj):
    """``obj`` with every NaN or infinite float replaced by None, so that the JSON is
    strict (nested dicts, lists and tuples; NumPy floats included)."""
    import math

    import numpy as np

    if isinstance(obj, dict):
        return {k: finite_or_none(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [finite_or_none(v) for v in obj]
    if isinstance(obj, (float, np.floating)):
        return float(obj) if math.isfinite(obj) else None
    return obj
