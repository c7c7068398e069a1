"""``armlab reproduce``: every experiment of the seed and ours, and one report.

A step is a module here defining ``ORDER`` (int, report order), ``TITLE`` and
``run(out_dir, fast) -> StepResult``. Steps are discovered, so each feature adds its
own file. A step compares the seed's printed figures with ours row by row and says,
in a sentence, why they differ. Steps call the experiment layer
(:mod:`armlab.experiments`) with the configuration of the command each row names, so a
reader can re-run that command and get the row's figure.
"""

from __future__ import annotations

import importlib
import pkgutil
from dataclasses import dataclass, field


@dataclass
class Row:
    """One line of the report: the seed's printed value beside ours."""

    item: str
    seed: str
    ours: str
    command: str
    note: str = ""

    def as_dict(self) -> dict:
        return {"item": self.item, "seed": self.seed, "ours": self.ours,
                "command": self.command, "note": self.note}


@dataclass
class StepResult:
    title: str
    rows: list = field(default_factory=list)
    figures: list = field(default_factory=list)   # paths relative to the report folder
    text: str = ""
    data: dict = field(default_factory=dict)


def command_text(argv: list[str]) -> str:
    return "armlab " + " ".join(argv)


def step_modules():
    mods = []
    for info in pkgutil.iter_modules(__path__):
        mod = importlib.import_module(f"{__name__}.{info.name}")
        if hasattr(mod, "run") and hasattr(mod, "ORDER"):
            mods.append(mod)
    return sorted(mods, key=lambda m: m.ORDER)
