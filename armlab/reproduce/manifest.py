"""A step's manifest: what ran, so that a rerun can tell a finished step it may reuse.

``<--out>/<step>/manifest.json`` is written twice: when the step starts
(``"finished": false``, which marks the folder as the runner's own) and, last of all
the step's files, when it ends (``"finished": true`` and its wall time). A step is
reused only when its manifest is finished and its config hash and armlab version
equal this run's. The config holds the step's name, ``--fast`` and a hash of every
file of the installed ``armlab`` package (code, URDFs, sweep specs): a step's figures
depend on the layers below it, not only on its own module, so any change to the code
redoes every step rather than mixing two codes' results in one report.
"""

from __future__ import annotations

import hashlib
import json
from functools import lru_cache
from pathlib import Path

import armlab
from armlab.io import atomic_write_json

MANIFEST = "manifest.json"


@lru_cache(maxsize=1)
def code_sha256() -> str:
    """SHA-256 over the path and bytes of every file of the armlab package (no caches)."""
    root = Path(armlab.__file__).parent
    digest = hashlib.sha256()
    for path in sorted(root.rglob("*")):
        if path.is_file() and "__pycache__" not in path.parts and path.suffix != ".pyc":
            digest.update(path.relative_to(root).as_posix().encode() + b"\0")
            digest.update(path.read_bytes())
    return digest.hexdigest()


def step_config(name: str, fast: bool) -> dict:
    """The configuration a step's results depend on."""
    return {"step": name, "fast": bool(fast), "code_sha256": code_sha256()}


def config_sha256(config: dict) -> str:
    return hashlib.sha256(json.dumps(config, sort_keys=True).encode()).hexdigest()


def manifest(name: str, fast: bool, finished: bool, wall_s: float | None = None) -> dict:
    config = step_config(name, fast)
    return {"config": config, "config_sha256": config_sha256(config),
            "armlab_version": armlab.__version__, "finished": finished, "wall_s": wall_s}


def write_manifest(folder: Path, record: dict) -> Path:
    return atomic_write_json(Path(folder) / MANIFEST, record)


def read_manifest(folder: Path) -> dict | None:
    """The folder's manifest, or None when it has none (or an unreadable one)."""
    try:
        record = json.loads((Path(folder) / MANIFEST).read_text())
    except (OSError, ValueError):
        return None
    return record if isinstance(record, dict) else None


def is_current(record: dict | None, name: str, fast: bool) -> bool:
    """Whether ``record`` is a finished run of step ``name`` with this run's config."""
    if not record or record.get("finished") is not True:
        return False
    want = manifest(name, fast, True)
    return (record.get("config_sha256") == want["config_sha256"]
            and record.get("armlab_version") == want["armlab_version"])
