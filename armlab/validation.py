"""Input checks that fail with one line naming the bad value."""

from __future__ import annotations

import math

import numpy as np

from armlab.errors import ArmlabInputError


def as_vector(name: str, value, size: int | None = None) -> np.ndarray:
    """``value`` as a finite 1-D float array of ``size`` entries, or a clear error."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ArmlabInputError(f"{name} must be a vector of numbers, got {value!r}") from None
    if arr.ndim != 1:
        raise ArmlabInputError(f"{name} must be a 1-D vector, got shape {arr.shape}")
    if size is not None and arr.size != size:
        raise ArmlabInputError(f"{name} must have {size} entries, got {arr.size}")
    bad = np.flatnonzero(~np.isfinite(arr))
    if bad.size:
        raise ArmlabInputError(f"{name}[{bad[0]}] is {arr[bad[0]]}: every entry must be finite")
    return arr


def positive_int(name: str, value) -> int:
    """``value`` as an int >= 1, or a clear error."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ArmlabInputError(f"{name} must be a positive integer, got {value!r}")
    if value < 1:
        raise ArmlabInputError(f"{name} must be a positive integer, got {value!r}")
    return int(value)


def positive_float(name: str, value) -> float:
    """``value`` as a finite float > 0, or a clear error."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise ArmlabInputError(f"{name} must be a positive number, got {value!r}")
    if not math.isfinite(value) or value <= 0:
        raise ArmlabInputError(f"{name} must be a positive finite number, got {value!r}")
    return float(value)
