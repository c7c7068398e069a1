"""Targets of ``armlab bench NAME``, one module each.

A module here with ``NAME`` (str), ``HELP`` (str), ``OPTIONS`` (its options, as
:class:`Option` declarations the ``armlab bench`` command turns into flags) and
``run(**options) -> dict`` is a benchmark. Adding a benchmark is adding a file.
"""

from __future__ import annotations

import importlib
import pkgutil
from dataclasses import dataclass


@dataclass(frozen=True)
class Option:
    """One option of a benchmark: ``flag`` (``"--repeat"``), its default, its kind
    (``"positive_int"``, ``"nonnegative_int"``, ``"positive_float"``, ``"flag"``,
    ``"str"`` or ``"choice"``), help text, and choices or metavar where they apply."""

    flag: str
    default: object
    kind: str
    help: str
    choices: tuple | None = None
    metavar: str | None = None

    @property
    def dest(self) -> str:
        return self.flag.lstrip("-").replace("-", "_")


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
