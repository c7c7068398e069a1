"""Run the reproduction steps: each finished or absent, reused while its manifest matches.

Each step writes into its own folder ``<out>/<step>/``, ending with its results
(``<step>.json``), its report section (``section.md``) and its finished manifest
(:mod:`armlab.reproduce.manifest`); ``report.md`` is rewritten after every step from
the steps finished so far. A rerun reuses each step whose manifest matches this run's
config and armlab version and runs the rest; ``force`` runs them all.

A step runs in its final folder, not in a staging one, because its rows print
commands that name the folder they write (``--out <out>/delay``). A previous finished
run of the step is set aside as ``.<step>.old`` meanwhile: when the step fails or is
interrupted, its folder is removed and the previous one put back, so an interrupt
leaves only finished steps. After a hard kill the next run does the same clean-up
(the unfinished folder is known by its ``"finished": false`` manifest, with which it
is created; hidden ``.<step>.new`` and ``.<step>.trash`` folders are the halves of a
creation or removal cut short).

The budget is checked before each step: a step starts only when its estimate (its
last wall time in this ``--out``, else the module's ``ESTIMATE_S``) fits in what is
left, or when it has none and some time is left; a running step is never cut short.
"""

from __future__ import annotations

import json
import math
import shutil
import signal
import sys
import threading
import time
from dataclasses import dataclass
from pathlib import Path

from armlab.errors import ArmlabInputError
from armlab.io import atomic_write_json, atomic_write_text, background_figures
from armlab.reproduce import sweep_progress
from armlab.reproduce.manifest import (MANIFEST, is_current, manifest, read_manifest,
                                       write_manifest)
from armlab.reproduce.report import render, render_section, result_record


@dataclass
class Outcome:
    """What became of one step in this run (``status``: a key of ``report.STATUS_TEXT``)."""

    name: str
    title: str
    status: str
    wall_s: float | None = None
    record: dict | None = None
    previous: tuple | None = None   # (wall_s, record) of a matching run --force redoes

    def as_dict(self) -> dict:
        return {"step": self.name, "title": self.title, "status": self.status,
                "rows": len(self.record["rows"]) if self.record else None,
                "wall_s": self.wall_s}


def _aside(out: Path, name: str) -> Path:
    return out / f".{name}.old"


def check_out(out: Path, steps) -> None:
    """Refuse an ``--out`` that is a file or holds a step-named folder not ours."""
    if out.exists() and not out.is_dir():
        raise ArmlabInputError(f"--out {str(out)!r} is an existing file, not a folder")
    for step in steps:
        folder = out / step.name
        if folder.exists() and read_manifest(folder) is None:
            raise ArmlabInputError(
                f"--out {str(out)!r} holds a folder {step.name!r} without a {MANIFEST} "
                "(not written by this armlab reproduce); remove it or choose another --out")


def _discard(folder: Path) -> None:
    """Remove a step folder: first renamed to ``.<step>.trash`` (atomic), so that a
    removal cut short leaves no step-named folder without a manifest."""
    trash = folder.with_name(f".{folder.name}.trash")
    shutil.rmtree(trash, ignore_errors=True)
    if folder.exists():
        folder.rename(trash)
    shutil.rmtree(trash, ignore_errors=True)


def recover(out: Path, name: str) -> None:
    """Undo what a hard-killed run left of step ``name``: an unfinished folder goes,
    the previous finished one comes back."""
    folder, aside = out / name, _aside(out, name)
    record = read_manifest(folder)
    if record is not None and record.get("finished") is not True:
        _discard(folder)
    for leftover in (f".{name}.trash", f".{name}.new"):
        shutil.rmtree(out / leftover, ignore_errors=True)
    if aside.exists():
        if folder.exists():
            shutil.rmtree(aside)
        else:
            aside.rename(folder)


def _undo(folder: Path, aside: Path) -> None:
    """Remove an unfinished step folder and restore the previous one; a second Ctrl-C
    meanwhile would leave both half-done, so it waits (main thread only)."""
    main = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN) if main else None
    try:
        _discard(folder)
        if aside.exists():
            aside.rename(folder)
    finally:
        if main:
            signal.signal(signal.SIGINT, previous)


def run_step(out: Path, step, fast: bool, progress: bool = False) -> tuple[dict, float]:
    """Run one step into ``out / step.name``: (its result record, its wall seconds)."""
    folder, aside = out / step.name, _aside(out, step.name)
    if folder.exists():
        folder.rename(aside)
    start = time.perf_counter()
    try:
        # the folder appears with its unfinished manifest (made aside, renamed in), so
        # that even a hard kill never leaves a step-named folder without one
        new = out / f".{step.name}.new"
        shutil.rmtree(new, ignore_errors=True)
        new.mkdir(parents=True)
        write_manifest(new, manifest(step.name, fast, finished=False))
        new.rename(folder)
        # the step's figures are drawn beside it; all are on disk before its manifest
        with sweep_progress(progress), background_figures():
            result = step.run(folder, fast)
        record = result_record(step.name, result)
        atomic_write_json(folder / f"{step.name}.json", record)
        atomic_write_text(folder / "section.md", "\n".join(render_section(record)))
        wall = time.perf_counter() - start
        write_manifest(folder, manifest(step.name, fast, finished=True, wall_s=wall))
    except BaseException:
        _undo(folder, aside)
        raise
    if aside.exists():
        shutil.rmtree(aside)
    return record, wall


def _load(out: Path, step, fast: bool, only, force: bool) -> Outcome:
    """The step's outcome before this run does anything: reused, pending or not selected."""
    folder = out / step.name
    record = read_manifest(folder)
    if is_current(record, step.name, fast):
        try:
            result = json.loads((folder / f"{step.name}.json").read_text())
        except (OSError, ValueError):
            result = None
        if result is not None:
            if not (force and (only is None or step.name in only)):
                return Outcome(step.name, step.title, "reused", record.get("wall_s"), result)
            return Outcome(step.name, step.title, "pending",
                           previous=(record.get("wall_s"), result))
    status = "pending" if only is None or step.name in only else "not-selected"
    return Outcome(step.name, step.title, status)


#: The whole job's full / --fast wall-time ratio when last measured on the project's
#: 2-core machine (1356 s / 270 s): a full step without an estimate of its own is
#: taken to cost this many times its --fast estimate.
FULL_OVER_FAST = 5.0


def estimate(out: Path, step, fast: bool) -> float | None:
    """The step's expected wall seconds: its last run in this ``out`` (same ``fast``),
    else the module's ``ESTIMATE_S``, else (full) :data:`FULL_OVER_FAST` times its
    --fast estimate, else None."""
    record = read_manifest(out / step.name)
    if (record and record.get("finished") is True and record.get("wall_s")
            and record.get("config", {}).get("fast") == bool(fast)):
        return float(record["wall_s"])
    own = step.estimate(fast)
    if own is None and not fast and step.estimate(True) is not None:
        return FULL_OVER_FAST * float(step.estimate(True))
    return own


def write_report(out: Path, outcomes: list[Outcome], fast: bool) -> Path:
    entries = [{"name": o.name, "title": o.title, "status": o.status, "wall_s": o.wall_s,
                "record": o.record} for o in outcomes]
    return atomic_write_text(out / "report.md", render(entries, fast))


class _StepBar:
    """A bar over the steps, each weighted by its estimate so that the ETA is in
    seconds (a step without one weighs the mean of the known ones)."""

    def __init__(self, todo: list[Outcome], estimates: dict, on: bool):
        known = [e for e in estimates.values() if e]
        fallback = sum(known) / len(known) if known else 1.0
        self.weight = {o.name: estimates[o.name] or fallback for o in todo}
        self.count, self.index, self.bar = len(todo), 0, None
        if on and todo:
            from tqdm import tqdm

            self.bar = tqdm(total=sum(self.weight.values()), desc="armlab reproduce",
                            file=sys.stderr, bar_format="{desc}: {percentage:3.0f}%|{bar}| "
                            "[{elapsed}<{remaining}]")

    def say(self, text: str) -> None:
        if self.bar is not None:
            self.bar.write(f"armlab reproduce: {text}", file=sys.stderr)

    def start(self, outcome: Outcome) -> None:
        self.index += 1
        if self.bar is not None:
            self.bar.set_description_str(
                f"armlab reproduce, step {self.index}/{self.count} {outcome.name}")

    def advance(self, outcome: Outcome) -> None:
        if self.bar is not None:
            self.bar.update(self.weight[outcome.name])

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def run_reproduce(out, steps, fast: bool, only=None, force: bool = False,
                  budget_s: float | None = None, progress: bool = True,
                  clock=time.monotonic) -> list[Outcome]:
    """Run ``steps`` (:class:`~armlab.reproduce.StepInfo` or alike) into ``out``.

    Args:
        only: names of the steps to run (the others are left as they are), or None.
        force: run the selected steps even where a finished manifest matches.
        budget_s: start no step that does not fit in what is left of it (None: no limit).
        clock: seconds, for the budget (a parameter so that tests can drive it).
    """
    out = Path(out)
    check_out(out, steps)
    out.mkdir(parents=True, exist_ok=True)
    for step in steps:
        recover(out, step.name)
    outcomes = [_load(out, s, fast, only, force) for s in steps]
    todo = [(s, o) for s, o in zip(steps, outcomes) if o.status == "pending"]
    estimates = {s.name: estimate(out, s, fast) for s, _ in todo}
    bar = _StepBar([o for _, o in todo], estimates, progress)
    reused = sum(o.status == "reused" for o in outcomes)
    if reused:
        bar.say(f"{reused} finished step(s) reused (manifest matches; --force redoes them)")
    start = clock()
    write_report(out, outcomes, fast)
    try:
        for step, outcome in todo:
            left = math.inf if budget_s is None else budget_s - (clock() - start)
            est = estimates[step.name]
            if left <= 0 or (est is not None and est > left):
                # a matching run that --force would have redone stays as it is
                outcome.status = "reused" if outcome.previous else "over-budget"
                if outcome.previous:
                    outcome.wall_s, outcome.record = outcome.previous
                bar.say(f"{step.name} not started: estimate {est or 0:.0f} s, "
                        f"{max(left, 0):.0f} s of the budget left")
                bar.advance(outcome)
                continue
            bar.start(outcome)
            outcome.record, outcome.wall_s = run_step(out, step, fast, progress)
            outcome.status = "ran"
            bar.advance(outcome)
            write_report(out, outcomes, fast)
    finally:
        bar.close()
    write_report(out, outcomes, fast)
    return outcomes
