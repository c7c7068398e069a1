"""Where Numba caches armlab's compiled kernels: a folder keyed by their sources.

Numba's on-disk cache checks a kernel against its own file only, not against the
files of the functions it inlines, so an edit of a shared primitive would leave stale
kernels behind. Every kernel module imports :data:`njit` from here instead of from
Numba: the cache lives in ``<cache>/armlab/numba-<hash>``, where the hash covers every
kernel source file, so any edit starts a fresh cache. ``NUMBA_CACHE_DIR`` (if set) is
the parent folder; otherwise ``$XDG_CACHE_HOME`` or ``~/.cache``, or the system temp
folder when those are not writable.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from pathlib import Path

import numba
from numba import njit  # noqa: F401  (re-exported: kernel modules import it from here)

_PACKAGE = Path(__file__).resolve().parent.parent
#: Every file whose functions are compiled, directly or inlined (a test checks that
#: every module importing :data:`njit` from here is listed).
KERNEL_SOURCES = (
    _PACKAGE / "models" / "kernels" / "vec3.py",
    _PACKAGE / "models" / "kernels" / "spring.py",
    _PACKAGE / "models" / "kernels" / "rnea.py",
    _PACKAGE / "models" / "kernels" / "scurve_energy.py",
    _PACKAGE / "models" / "kernels" / "aba.py",
    _PACKAGE / "models" / "kernels" / "arm_model.py",
    _PACKAGE / "models" / "kernels" / "integrators.py",
    _PACKAGE / "models" / "kernels" / "friction_plant.py",
    _PACKAGE / "models" / "kernels" / "delay_plant.py",
    _PACKAGE / "models" / "kernels" / "encoder.py",
    _PACKAGE / "models" / "kernels" / "delay_ticks.py",
    _PACKAGE / "controllers" / "predictor_kernels.py",
    _PACKAGE / "controllers" / "tracking_kernels.py",
)


def kernel_digest() -> str:
    h = hashlib.sha256(numba.__version__.encode())
    for path in KERNEL_SOURCES:
        h.update(path.name.encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


def _writable(folder: Path) -> bool:
    try:
        folder.mkdir(parents=True, exist_ok=True)
        probe = folder / f".probe-{os.getpid()}"
        probe.write_bytes(b"")
        probe.unlink()
        return True
    except OSError:
        return False


def cache_dir() -> Path:
    parent = os.environ.get("NUMBA_CACHE_DIR") or os.environ.get("XDG_CACHE_HOME")
    base = Path(parent) if parent else Path.home() / ".cache"
    folder = base / "armlab" / f"numba-{kernel_digest()}"
    if not _writable(folder):
        folder = Path(tempfile.gettempdir()) / "armlab" / f"numba-{kernel_digest()}"
        folder.mkdir(parents=True, exist_ok=True)
    return folder


# Numba reads this when each @njit(cache=True) function is decorated, i.e. when the
# kernel modules are imported after this one.
numba.config.CACHE_DIR = str(cache_dir())
