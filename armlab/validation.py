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


_NUMBER = (int, float, np.floating, np.integer)


def finite_float(name: str, value, lo: float | None = None, *, lo_open: bool = False,
                 hi: float | None = None, hi_open: bool = False, unit: str = "") -> float:
    """``value`` as a finite float, at least ``lo`` and at most ``hi`` where given (strictly,
    with ``lo_open`` / ``hi_open``), or an error naming it and its unit."""
    u = f" {unit}" if unit else ""
    if isinstance(value, bool) or not isinstance(value, _NUMBER) or not math.isfinite(value):
        raise ArmlabInputError(f"{name} must be a finite number{u}, got {value!r}")
    if lo is not None and (value <= lo if lo_open else value < lo):
        raise ArmlabInputError(f"{name} must be {'>' if lo_open else '>='} {lo:g}{u}, "
                               f"got {value!r}")
    if hi is not None and (value >= hi if hi_open else value > hi):
        raise ArmlabInputError(f"{name} must be {'<' if hi_open else '<='} {hi:g}{u}, "
                               f"got {value!r}")
    return float(value)


def nonnegative_float(name: str, value, unit: str = "") -> float:
    """``value`` as a finite float >= 0, or an error naming it and its unit."""
    return finite_float(name, value, 0.0, unit=unit)


def probability(name: str, value, upper_open: bool = True) -> float:
    """``value`` as a probability in [0, 1) (or [0, 1] with ``upper_open=False``)."""
    if isinstance(value, bool) or not isinstance(value, _NUMBER) or not math.isfinite(value) \
            or value < 0 or value > 1 or (upper_open and value == 1):
        raise ArmlabInputError(f"{name} must be in [0, 1{')' if upper_open else ']'}, "
                               f"got {value!r}")
    return float(value)
