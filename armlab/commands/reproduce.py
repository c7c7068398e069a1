"""``armlab reproduce``: run every experiment and write report.md (see armlab.reproduce)."""

from __future__ import annotations

from pathlib import Path

from armlab.cli import add_json_flag, emit


def register(sub) -> None:
    p = sub.add_parser("reproduce", help="run every experiment of the seed and write report.md")
    p.add_argument("--fast", action="store_true",
                   help="coarser sweeps, fewer samples and generations (stated in the report)")
    p.add_argument("--out", default="results/reproduce", metavar="DIR",
                   help="report folder (default results/reproduce)")
    p.add_argument("--only", default=None, metavar="STEP,...",
                   help="run only these steps (module names, e.g. foundation)")
    add_json_flag(p)
    p.set_defaults(run=run, keeps_finished=True)


def run(args) -> int:
    from armlab.errors import ArmlabInputError
    from armlab.reproduce import step_modules
    from armlab.reproduce.report import run_all

    only = None
    if args.only:
        names = {m.__name__.rsplit(".", 1)[-1] for m in step_modules()}
        only = [s.strip() for s in args.only.split(",") if s.strip()]
        bad = [s for s in only if s not in names]
        if bad:
            raise ArmlabInputError(f"unknown step {bad[0]!r}: expected one of "
                                   f"{', '.join(sorted(names))}")
    out = Path(args.out)
    results, wall = run_all(out, args.fast, only, progress=not args.json)
    summary = {"report": str(out / "report.md"), "fast": args.fast,
               "steps": [{"title": r.title, "rows": len(r.rows), "wall_s": wall[r.title]}
                         for r in results], "wall_s": sum(wall.values())}
    emit(args, summary, f"wrote {out / 'report.md'} in {summary['wall_s']:.1f} s")
    return 0
