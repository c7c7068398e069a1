"""``armlab bench NAME``: speed figures of the hot paths (see armlab.benchmarks).

Parse each benchmark's declared options, call its ``run``, emit.
"""

from __future__ import annotations

import platform

from armlab.commands.options import (
    add_json_flag,
    emit,
    nonnegative_int,
    positive_float,
    positive_int,
)

_TYPES = {"positive_int": positive_int, "nonnegative_int": nonnegative_int,
          "positive_float": positive_float, "str": str, "choice": str}


def register(sub) -> None:
    from armlab.benchmarks import benchmark_modules

    p = sub.add_parser("bench", help="speed benchmarks of the hot paths")
    bsub = p.add_subparsers(dest="bench_name", metavar="NAME", parser_class=type(p))
    bsub.required = True
    for mod in benchmark_modules():
        b = bsub.add_parser(mod.NAME, help=mod.HELP)
        for opt in mod.OPTIONS:
            if opt.kind == "flag":
                b.add_argument(opt.flag, action="store_true", help=opt.help)
            else:
                b.add_argument(opt.flag, type=_TYPES[opt.kind], default=opt.default,
                               choices=opt.choices, metavar=opt.metavar, help=opt.help)
        add_json_flag(b)
        b.set_defaults(run=_runner(mod))


def _runner(mod):
    def run(args) -> int:
        result = dict(mod.run(**{opt.dest: getattr(args, opt.dest) for opt in mod.OPTIONS}))
        result["benchmark"] = mod.NAME
        result["machine"] = f"{platform.machine()}, {platform.python_implementation()} " \
                            f"{platform.python_version()}"
        text = "\n".join(f"{k}: {v:.4g}" if isinstance(v, float) else f"{k}: {v}"
                         for k, v in result.items())
        emit(args, result, text)
        return 0

    return run
