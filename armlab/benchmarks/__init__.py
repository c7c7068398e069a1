"""Targets of ``armlab bench NAME``, one module each.

A module here with ``NAME`` (str), ``HELP`` (str), ``register(parser)`` (its options)
and ``run(args) -> dict`` is a benchmark. Adding a benchmark is adding a file.
"""

from __future__ import annotations

import importlib
import pkgutil


def benchmark_modules():
    mods = []
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
        mod = importlib.import_module(f"{__name__}.{info.name}")
        if hasattr(mod, "NAME") and hasattr(mod, "run"):
            mods.append(mod)
    return mods


def time_call(fn, repeat: int = 5, number: int | None = None, min_time: float = 0.2) -> float:
    """Best-of-``repeat`` seconds per call of ``fn()`` (timeit-style autorange)."""
    import timeit

    timer = timeit.Timer(fn)
    if number is None:
        number = 1
        while timer.timeit(number) < min_time / repeat and number < 10**7:
            number *= 2
    return min(timer.repeat(repeat=repeat, number=number)) / number
