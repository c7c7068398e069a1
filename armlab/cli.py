"""armlab: adaptive, delay-compensating and energy-optimal control of robot arms on Drake.

The ``armlab`` command. Every subcommand takes ``--json`` (one JSON object on stdout) and, when it writes
files, ``--out DIR``. Bad input ends with one line ``armlab: error: ...`` naming the
bad value and exit status 2, before anything is written.
"""

from __future__ import annotations

import argparse
import sys

from armlab.commands.options import (
    EXIT_BAD_INPUT,
    EXIT_INTERRUPTED,
    _Parser,
    check_outputs,
)
from armlab.commands.out_folder import add_overwrite_flags, claim, record_run
from armlab.errors import ArmlabInputError


def build_parser() -> argparse.ArgumentParser:
    from armlab.commands import command_modules

    parser = _Parser(prog="armlab", description=__doc__.splitlines()[0].split(": ", 1)[1])
    from armlab import __version__

    parser.add_argument("--version", action="version", version=f"armlab {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    for module in command_modules():
        module.register(sub)
    add_overwrite_flags(parser)
    return parser


def _caused_by_interrupt(exc: BaseException) -> bool:
    seen = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, KeyboardInterrupt):
            return True
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return False


def _join_negative_numbers(argv: list[str]) -> list[str]:
    """``--noise -1e-3`` as ``--noise=-1e-3`` (also a list, ``--friction -0.5,0.3``):
    argparse takes "-1e-3" for an option (its negative-number test misses exponents
    and lists) and would not name the value."""
    out: list[str] = []
    for tok in argv:
        prev = out[-1] if out else ""
        if (tok.startswith("-") and prev.startswith("--") and "=" not in prev
                and all(_is_number(t) for t in tok.split(","))):
            out[-1] = f"{prev}={tok}"
        else:
            out.append(tok)
    return out


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def main(argv=None) -> int:
    try:
        parser = build_parser()
        argv = _join_negative_numbers(list(sys.argv[1:] if argv is None else argv))
        _Parser.argv = tuple(argv)
        args = parser.parse_args(argv)
        from contextlib import nullcontext

        from armlab.io import result_set

        # one command, one result: an interrupt removes the files it created, except
        # for commands that keep each finished part (sweeps, reproduce)
        check_outputs(args)
        claimed = claim(parser, args, argv)
        keeps = getattr(args, "keeps_finished", False)
        with nullcontext() if keeps else result_set():
            code = int(args.run(args) or 0)
            record_run(claimed)
            return code
    except ArmlabInputError as exc:
        print(f"armlab: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("armlab: interrupted; no partial result files were left", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        # the reader stopped (``armlab ... | head``): results on disk are whole; say
        # nothing more to a closed pipe
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
    except ImportError as exc:
        # Ctrl-C while a compiled module (pydrake) initializes can surface as ImportError;
        # a genuine import failure (a broken install) keeps its traceback
        if _caused_by_interrupt(exc):
            print("armlab: interrupted while starting; nothing was written", file=sys.stderr)
            return EXIT_INTERRUPTED
        raise


if __name__ == "__main__":
    sys.exit(main())
