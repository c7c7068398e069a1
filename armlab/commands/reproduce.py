"""``armlab reproduce``: run every experiment and write report.md (see armlab.reproduce)."""

from __future__ import annotations

import time
from pathlib import Path

from armlab.commands.options import add_json_flag, emit


#: The default budget of one sitting, minutes: the main job's bound on 2 cores.
DEFAULT_BUDGET_MIN = 10.0


def register(sub) -> None:
    p = sub.add_parser("reproduce", help="run every experiment of the seed and write report.md",
                       description="Run every experiment of the seed and write report.md. "
                       "Each step writes its folder and its report section as it finishes; "
                       "a rerun reuses the steps whose manifest matches (same options, code "
                       "and armlab version) and runs the rest. Try --fast first.")
    p.add_argument("--fast", action="store_true",
                   help="coarser sweeps, fewer samples and generations (stated in the report)")
    p.add_argument("--out", default="results/reproduce", metavar="DIR",
                   help="report folder (default results/reproduce)")
    p.add_argument("--only", default=None, metavar="STEP,...",
                   help="run only these steps (module names, e.g. foundation)")
    p.add_argument("--force", action="store_true",
                   help="redo the (selected) steps even where a finished one matches")
    p.add_argument("--budget", type=float, default=DEFAULT_BUDGET_MIN, metavar="MINUTES",
                   help="start no step that its estimate says would end past this many "
                        f"minutes (default {DEFAULT_BUDGET_MIN:g}: one sitting stays short; "
                        "0: no limit); a rerun continues with the rest")
    p.add_argument("--no-progress", action="store_true", help="no progress bars")
    add_json_flag(p)
    p.set_defaults(run=run, keeps_finished=True)


def _selected(text: str | None, steps) -> list[str] | None:
    from armlab.errors import ArmlabInputError

    if not text:
        return None
    names = [s.name for s in steps]
    only = [s.strip() for s in text.split(",") if s.strip()]
    bad = [s for s in only if s not in names]
    if bad:
        raise ArmlabInputError(f"--only: unknown step {bad[0]!r}: expected one of "
                               f"{', '.join(sorted(names))}")
    return only


def run(args) -> int:
    from armlab.reproduce import discover_steps
    from armlab.reproduce.runner import run_reproduce
    from armlab.validation import positive_float

    steps = discover_steps()
    only = _selected(args.only, steps)
    budget_s = None if args.budget == 0 else 60.0 * positive_float("--budget", args.budget)
    out = Path(args.out)
    start = time.perf_counter()
    outcomes = run_reproduce(out, steps, args.fast, only, args.force, budget_s,
                             progress=not (args.json or args.no_progress))
    wall = time.perf_counter() - start
    count = {k: sum(o.status == k for o in outcomes) for k in ("ran", "reused", "over-budget")}
    summary = {"report": str(out / "report.md"), "fast": args.fast, "wall_s": wall,
               "steps": [o.as_dict() for o in outcomes], **{k.replace("-", "_"): n
                                                            for k, n in count.items()}}
    text = (f"wrote {out / 'report.md'} in {wall:.1f} s: {count['ran']} step(s) ran, "
            f"{count['reused']} reused")
    if count["over-budget"]:
        text += f", {count['over-budget']} over the budget (run again to continue)"
    emit(args, summary, text)
    return 0
