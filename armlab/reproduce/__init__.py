"""``armlab reproduce``: every experiment of the seed and ours, and one report.

A step is a module here defining ``ORDER`` (int, report order), ``TITLE``,
``ESTIMATE_S`` (``(fast, full)`` wall seconds on the project's 2-core machine, for the
budget and the progress bar's ETA) and ``run(out_dir, fast) -> StepResult``. Steps are
discovered, so each feature adds its own file; :func:`discover_steps` finds them without
importing them, so that a rerun that reuses every step stays quick
(:mod:`armlab.reproduce.runner`). A step compares the seed's printed figures with ours row by row and says,
in a sentence, why they differ. Steps call the experiment layer
(:mod:`armlab.experiments`) with the configuration of the command each row names, so a
reader can re-run that command and get the row's figure.
"""

from __future__ import annotations

import ast
import hashlib
import importlib
import pkgutil
from dataclasses import dataclass, field
from pathlib import Path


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


@dataclass(frozen=True)
class StepInfo:
    """A step found in the source: its name, report order, cost estimate, source hash."""

    name: str
    order: int
    estimate_s: tuple
    source_sha256: str

    def module(self):
        """Import the step's module (only when the step is to run)."""
        return importlib.import_module(f"{__name__}.{self.name}")


def _literal(tree: ast.Module, name: str):
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(
                isinstance(t, ast.Name) and t.id == name for t in node.targets):
            return ast.literal_eval(node.value)
    return None


def discover_steps() -> list[StepInfo]:
    """Every step module of this package, in report order, read with ``ast``.

    A module is a step when it defines ``ORDER`` and a top-level ``run``; a step
    without ``ESTIMATE_S`` counts as free for the budget.
    """
    steps = []
    for info in pkgutil.iter_modules(__path__):
        source = (Path(__path__[0]) / f"{info.name}.py").read_bytes() if not info.ispkg else b""
        tree = ast.parse(source)
        order = _literal(tree, "ORDER")
        runs = any(isinstance(n, ast.FunctionDef) and n.name == "run" for n in tree.body)
        if order is None or not runs:
            continue
        estimate = tuple(_literal(tree, "ESTIMATE_S") or (0.0, 0.0))
        steps.append(StepInfo(info.name, order, estimate, hashlib.sha256(source).hexdigest()))
    return sorted(steps, key=lambda s: s.order)


#: whether the sweeps inside a step draw their own progress bar (set by the runner)
_PROGRESS = {"sweeps": False}


def run_step_sweep(name: str, parent):
    """Run the shipped sweep ``name`` on 2 workers into ``parent / <sweep name>``, with
    a progress bar of its own while the runner shows one (:mod:`armlab.reproduce.runner`).

    Returns:
        (sweep, its folder, the runner's :class:`~armlab.batch.runner.SweepReport`).
    """
    from armlab.batch.runner import run_sweep
    from armlab.batch.spec import load_sweep

    sweep = load_sweep(name)
    folder = Path(parent) / sweep.name
    return sweep, folder, run_sweep(sweep, folder, workers=2, progress=_PROGRESS["sweeps"])
