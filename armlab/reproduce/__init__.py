"""``armlab reproduce``: every experiment of the seed and ours, and one report.

A step is a module here defining ``ORDER`` (int, report order), ``TITLE``,
``ESTIMATE_S`` (``(fast, full)`` wall seconds on the project's 2-core machine, None
where not measured; for the budget and the progress bar's ETA) and
``run(out_dir, fast) -> StepResult``. ``out_dir`` is the step's own folder,
``<--out>/<module name>``, and the figures a step lists are relative to it. Steps are
discovered, so each feature adds its own file; :func:`discover_steps` reads them with
``ast`` without importing them, so that a rerun that reuses every step never loads
Drake (:mod:`armlab.reproduce.runner`). A step compares the seed's printed figures with
ours row by row and says, in a sentence, why they differ. Steps call the experiment
layer (:mod:`armlab.experiments`) with the configuration of the command each row
names, so a reader can re-run that command and get the row's figure.
"""

from __future__ import annotations

import ast
import importlib
import pkgutil
from contextlib import contextmanager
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


@dataclass(frozen=True)
class StepInfo:
    """A step found in the source: module name, report order, title, cost estimate."""

    name: str
    order: int
    title: str
    estimate_s: tuple = (None, None)

    def estimate(self, fast: bool):
        """The step's wall seconds on the project's 2-core machine, or None."""
        return self.estimate_s[0 if fast else 1]

    def run(self, out_dir: Path, fast: bool) -> StepResult:
        """Import the step's module (only now: it loads Drake) and run it."""
        return importlib.import_module(f"{__name__}.{self.name}").run(out_dir, fast)


def _literal(tree: ast.Module, name: str):
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(
                isinstance(t, ast.Name) and t.id == name for t in node.targets):
            return ast.literal_eval(node.value)
    return None


def discover_steps() -> list[StepInfo]:
    """Every step module of this package, in report order, read with ``ast``.

    A module is a step when it defines ``ORDER`` and a top-level ``run``.
    """
    steps = []
    for info in pkgutil.iter_modules(__path__):
        if info.ispkg:
            continue
        tree = ast.parse((Path(__path__[0]) / f"{info.name}.py").read_bytes())
        order = _literal(tree, "ORDER")
        runs = any(isinstance(n, ast.FunctionDef) and n.name == "run" for n in tree.body)
        if order is None or not runs:
            continue
        estimate = tuple(_literal(tree, "ESTIMATE_S") or (None, None))
        steps.append(StepInfo(info.name, order, _literal(tree, "TITLE") or info.name, estimate))
    return sorted(steps, key=lambda s: s.order)


#: whether the sweeps inside a step draw their own progress bar (see sweep_progress)
_PROGRESS = {"sweeps": False}


@contextmanager
def sweep_progress(on: bool):
    """Inside the block, every :func:`run_step_sweep` draws a bar (scenarios, ETA)."""
    before, _PROGRESS["sweeps"] = _PROGRESS["sweeps"], on
    try:
        yield
    finally:
        _PROGRESS["sweeps"] = before


def sweeps_show_progress() -> bool:
    """Whether a sweep a step runs should draw its bar (inside :func:`sweep_progress`)."""
    return _PROGRESS["sweeps"]


def run_step_sweep(name: str, parent, executor=None):
    """Run the shipped sweep ``name`` on 2 workers into ``parent / <sweep name>``, with
    a progress bar of its own inside :func:`sweep_progress`; a scenario another sweep
    under ``parent`` has stored (the same kind, params and seed) is copied, not run.
    ``executor``: the step's pool (:func:`~armlab.batch.runner.shared_pool`), shared by
    its sweeps.

    Returns:
        (sweep, its folder, the runner's :class:`~armlab.batch.runner.SweepReport`).
    """
    from armlab.batch.runner import run_sweep, sweep_folders
    from armlab.batch.spec import load_sweep

    sweep = load_sweep(name)
    folder = Path(parent) / sweep.name
    return sweep, folder, run_sweep(sweep, folder, workers=2, progress=sweeps_show_progress(),
                                    reuse=sweep_folders(parent), executor=executor)
