"""``armlab bench NAME``: speed figures of the hot paths (see armlab.benchmarks)."""

from __future__ import annotations

import platform

from armlab.cli import add_json_flag, emit


def register(sub) -> None:
    from armlab.benchmarks import benchmark_modules

    p = sub.add_parser("bench", help="speed benchmarks of the hot paths")
    bsub = p.add_subparsers(dest="bench_name", metavar="NAME", parser_class=type(p))
    bsub.required = True
    for mod in benchmark_modules():
        b = bsub.add_parser(mod.NAME, help=mod.HELP)
        mod.register(b)
        add_json_flag(b)
        b.set_defaults(run=_runner(mod))


def _runner(mod):
    def run(args) -> int:
        result = dict(mod.run(args))
        result["benchmark"] = mod.NAME
        result["machine"] = f"{platform.machine()}, {platform.python_implementation()} " \
                            f"{platform.python_version()}"
        text = "\n".join(f"{k}: {v:.4g}" if isinstance(v, float) else f"{k}: {v}"
                         for k, v in result.items())
        emit(args, result, text)
        return 0

    return run
