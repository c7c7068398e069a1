"""``armlab sweep SPEC``: run a list or grid of scenarios, locally or on Dask."""

from __future__ import annotations

from pathlib import Path

from armlab.cli import EXIT_INTERRUPTED, add_json_flag, emit, positive_int


def register(sub) -> None:
    p = sub.add_parser("sweep", help="run a sweep spec (TOML/YAML) on local workers or Dask")
    p.add_argument("spec", metavar="SPEC",
                   help="sweep spec file (.toml or .yaml), or the name of a shipped sweep: "
                        "delay-stability, predictor-accuracy, ga-seeds, es-tuning (and their -fast "
                        "versions)")
    p.add_argument("--workers", type=positive_int, default=1,
                   help="local worker processes (default 1: in this process)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="dask.distributed scheduler address, e.g. tcp://host:8786")
    p.add_argument("--out", default=None, metavar="DIR",
                   help="result folder (default results/sweeps/<spec name>)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    add_json_flag(p)
    p.set_defaults(run=run, keeps_finished=True)


def run(args) -> int:
    from armlab.batch.runner import run_sweep
    from armlab.batch.spec import load_sweep

    sweep = load_sweep(args.spec)
    out = Path(args.out) if args.out else Path("results") / "sweeps" / sweep.name
    try:
        report = run_sweep(sweep, out, workers=args.workers, scheduler=args.scheduler,
                           progress=not args.no_progress)
    except KeyboardInterrupt:
        import sys

        print(f"armlab: interrupted; completed scenarios are kept under {out}; "
              "rerun the same command to resume", file=sys.stderr)
        return EXIT_INTERRUPTED
    result = report.as_dict()
    result.update({"name": sweep.name, "out": str(out), "table": str(out / "table.csv")})
    emit(args, result, f"{sweep.name}: {report.ran} run, {report.skipped} already complete, "
                       f"{report.errors} errors, {report.wall_s:.1f} s; table {out / 'table.csv'}")
    return 0
