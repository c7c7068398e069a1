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
import pickle
import tempfile
from contextlib import contextmanager
from pathlib import Path

#: files created inside the innermost :func:`result_set`, or None outside one
_created: list[Path] | None = None
#: (the writer process's pool, its pending writes, the pid that owns them) inside
#: :func:`background_figures`
_writer: tuple | None = None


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


def _nearest_folder(path: Path) -> Path:
    folder = path
    while not folder.exists() and folder != folder.parent:
        folder = folder.parent
    return folder


def _probe(flag: str, path: Path, folder: Path) -> None:
    """Raise unless a file can be created in ``folder`` (probed with a temporary file:
    permission bits do not bind root, and a read-only mount shows only on writing)."""
    from armlab.errors import ArmlabInputError

    if not folder.is_dir():
        raise ArmlabInputError(f"cannot write {flag} {str(path)!r}: {str(folder)!r} is not a "
                               "folder")
    try:
        with tempfile.TemporaryFile(dir=folder, prefix=".armlab.", suffix=".probe"):
            pass
    except OSError as exc:
        raise ArmlabInputError(f"cannot write {flag} {str(path)!r}: folder {str(folder)!r} "
                               f"is not writable ({exc.strerror})") from None


def check_output_file(path: str | Path, flag: str) -> Path:
    """``path`` as a Path if a result file can be written there, else ArmlabInputError
    naming ``flag`` and the value. Call it before any heavy work, so that a bad path
    fails in a second, not after the run. Nothing is created here; the writers create
    missing folders on the way (:func:`atomic_write_bytes`), so the nearest existing
    folder must be writable."""
    from armlab.errors import ArmlabInputError

    path = Path(path)
    if str(path) in ("", "."):
        raise ArmlabInputError(f"{flag} path {str(path)!r} is not a file name")
    if path.is_dir():
        raise ArmlabInputError(f"{flag} path {str(path)!r} is a directory")
    _probe(flag, path, _nearest_folder(path.parent))
    return path


def check_output_dir(path: str | Path, flag: str = "--out") -> Path:
    """``path`` as a Path if result files can be written under it (an existing
    writable folder, or a missing one whose nearest existing parent is writable),
    else ArmlabInputError naming ``flag`` and the value (a file there, a read-only
    folder)."""
    from armlab.errors import ArmlabInputError

    path = Path(path)
    if path.exists() and not path.is_dir():
        raise ArmlabInputError(f"{flag} {str(path)!r} is a file, not a folder")
    _probe(flag, path, _nearest_folder(path))
    return path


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


def _png(fig, kwargs: dict) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", metadata={"Software": None}, **kwargs)
    return buf.getvalue()


def atomic_savefig(fig, path: str | Path, close: bool = True, **kwargs) -> Path:
    """Save a matplotlib figure as PNG atomically (metadata stripped for determinism).

    The figure is closed afterwards unless ``close=False``: pyplot keeps every open
    figure alive, and batch runs draw hundreds. Inside :func:`background_figures` a
    figure that pickles is drawn and written by the writer process instead (the same
    bytes: a figure unpickled draws as the original), and the file appears when
    :func:`wait_for_figures` returns.
    """
    import matplotlib.pyplot as plt

    if _writer is not None and _writer[2] == os.getpid():  # not in a forked child
        try:
            payload = pickle.dumps(fig)
        except (pickle.PicklingError, TypeError, AttributeError):
            payload = None  # a figure holding an unpicklable callback: drawn here
        if payload is not None:
            if close:
                plt.close(fig)
            path = Path(path)
            if not path.exists() and _created is not None:
                _created.append(path)
            _writer[1].append(_writer[0].submit(_draw_and_write, payload, str(path), kwargs))
            return path
    data = _png(fig, kwargs)
    if close:
        plt.close(fig)
    return atomic_write_bytes(path, data)


def _draw_and_write(payload: bytes, path: str, kwargs: dict) -> None:
    """The writer process's job: unpickle, draw, write atomically."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = pickle.loads(payload)
    data = _png(fig, kwargs)
    plt.close(fig)
    atomic_write_bytes(path, data)


@contextmanager
def background_figures():
    """Inside, :func:`atomic_savefig` hands each figure to one spawned process that
    draws and writes it, so that the drawing (~0.2 s a panel grid) runs beside the
    computing that follows; leaving waits for every figure (the first error raised).
    Nested, the outer block's process writes."""
    global _writer
    if _writer is not None:
        yield
        return
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    pool = ProcessPoolExecutor(max_workers=1, mp_context=multiprocessing.get_context("spawn"))
    _writer = (pool, [], os.getpid())
    try:
        yield
        wait_for_figures()
    finally:
        _writer = None
        pool.shutdown(wait=True, cancel_futures=True)


def wait_for_figures() -> None:
    """Wait until every figure handed to the writer so far is on disk (the first
    writer error raised); nothing outside :func:`background_figures`."""
    if _writer is None or _writer[2] != os.getpid():
        return
    pending = _writer[1]
    while pending:
        pending.pop(0).result()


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


#: The formats :func:`read_data_file` reads, by suffix.
DATA_SUFFIXES = {".toml": "toml", ".yaml": "yaml", ".yml": "yaml", ".json": "json"}


def read_data_file(path: str | Path, what: str, hint: str = "",
                   suffixes=(".toml", ".yaml", ".yml", ".json")):
    """The data of a TOML, YAML or JSON file (by suffix), or one ArmlabInputError line
    naming ``what`` (e.g. "spec file") and the path: unreadable (``hint`` appended),
    a suffix not in ``suffixes``, or malformed."""
    import json as json_
    import tomllib

    from armlab.errors import ArmlabInputError

    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise ArmlabInputError(f"cannot read {what} {str(path)!r}: {exc.strerror}"
                               f"{hint}") from None
    suffix = path.suffix.lower()
    if suffix not in suffixes:
        raise ArmlabInputError(f"{what} {str(path)!r} must end in {', '.join(suffixes)}")
    try:
        kind = DATA_SUFFIXES[suffix]
        if kind == "toml":
            return tomllib.loads(text)
        if kind == "json":
            return json_.loads(text)
        import yaml

        return yaml.safe_load(text)
    except Exception as exc:  # TOMLDecodeError, JSONDecodeError, yaml.YAMLError
        if isinstance(exc, ArmlabInputError):
            raise
        msg = str(exc).replace("\n", " ")
        raise ArmlabInputError(f"malformed {what} {str(path)!r}: {msg}") from None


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
