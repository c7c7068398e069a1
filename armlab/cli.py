"""armlab: adaptive, delay-compensating and energy-optimal control of robot arms on Drake.

The ``armlab`` command. Every subcommand takes ``--json`` (one JSON object on stdout) and, when it writes
files, ``--out DIR``. Bad input ends with one line ``armlab: error: ...`` naming the
bad value and exit status 2, before anything is written.
"""

from __future__ import annotations

import argparse
import json
import math
import sys

from armlab.errors import ArmlabInputError

EXIT_BAD_INPUT = 2
EXIT_INTERRUPTED = 130


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line and exit status 2."""

    #: the command line being parsed (set by main), to name a misspelt flag
    argv: tuple = ()

    def error(self, message):
        # "armlab: error: " is printed by main(); name the subcommand, not "armlab" again
        where = " ".join(self.prog.split()[1:])
        message = self._misspelt(message)
        raise ArmlabInputError(f"{where}: {message}" if where else message)

    def _misspelt(self, message: str) -> str:
        """A flag this parser does not know, with the closest one it does, instead of
        what argparse says first (often "--delay is required" for ``--dealy 1``)."""
        import difflib

        known = [o for o in self._option_string_actions if o.startswith("--")]
        unknown = [tok.split("=", 1)[0] for tok in _Parser.argv
                   if tok.startswith("--") and tok.split("=", 1)[0] not in known]
        if not unknown or not known or self._subparsers is not None:
            return message
        close = difflib.get_close_matches(unknown[0], known, n=1)
        hint = f" (did you mean {close[0]}?)" if close else ""
        return f"unrecognized argument {unknown[0]}{hint}"


def _int_at_least(minimum: int, what: str):
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            value = None
        if value is None or value < minimum:
            raise argparse.ArgumentTypeError(f"must be {what}, got {text!r}")
        return value

    parse.__name__ = what.replace(" ", "_")
    return parse


positive_int = _int_at_least(1, "a positive integer")
nonnegative_int = _int_at_least(0, "an integer >= 0")


def positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a positive number, got {text!r}") from None
    if not math.isfinite(value) or value <= 0:
        raise argparse.ArgumentTypeError(f"must be a positive finite number, got {text!r}")
    return value


def float_list(text: str) -> list[float]:
    """Comma-separated floats, e.g. ``0,0.5,-1``; NaN/inf are caught later by name."""
    try:
        return [float(t) for t in text.split(",") if t.strip() != ""]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"must be comma-separated numbers, got {text!r}") from None


def add_json_flag(p: argparse.ArgumentParser) -> None:
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")


def add_out_option(p: argparse.ArgumentParser, default: str = "results") -> None:
    p.add_argument("--out", default=default, metavar="DIR",
                   help=f"folder for result files (default: {default})")


def add_model_options(p: argparse.ArgumentParser, arms=("right", "left"),
                      damping_help: str | None = None) -> None:
    """The modelling switches every command shares (see armlab.models.options);
    ``damping_help`` rewords ``--damping`` for a command that gives it to the plant
    only."""
    p.add_argument("--arm", default="right", choices=arms, help="which arm (default: right)")
    p.add_argument("--hand", action="store_true",
                   help="include the hand link's mass (default: the seed's 7 links)")
    p.add_argument("--damping", action="store_true",
                   help=damping_help or "include the manufacturer's joint damping, "
                                        "0.7 N m s/rad")
    p.add_argument("--no-spring", action="store_true", help="switch the S1 spring off")
    p.add_argument("--gravity", type=positive_float, default=None, metavar="G",
                   help="gravitational acceleration, m/s^2 (default 9.81)")
    add_chain_options(p)


def add_chain_options(p: argparse.ArgumentParser, scope: str = "") -> None:
    """``--urdf``, ``--base``, ``--tip``: which arm (any serial chain of a URDF);
    ``scope`` prefixes the help of a command where they apply to one mode only."""
    p.add_argument("--urdf", default=None, metavar="PATH",
                   help=f"{scope}a URDF: a Baxter with the manufacturer's joint names, or "
                        "any serial arm (the chain from --base to --tip)")
    p.add_argument("--base", default=None, metavar="LINK",
                   help=f"{scope}the chain's base link, welded to the world (default: "
                        "Baxter's 'base', or the URDF's root link)")
    p.add_argument("--tip", default=None, metavar="LINK",
                   help=f"{scope}the chain's tip link (default: Baxter's <arm>_hand, or the "
                        "end of the URDF's only chain)")


def add_html_option(p: argparse.ArgumentParser) -> None:
    p.add_argument("--html", default=None, metavar="PATH",
                   help="also write a self-contained HTML replay of the motion (Meshcat "
                        "recording; opens offline in a browser)")


def check_html(args):
    """The ``--html`` path, checked before any work (one line naming it), or None."""
    if getattr(args, "html", None) is None:
        return None
    from armlab.diagrams.replay import check_html_path

    return check_html_path(args.html)


def replay_record(infos) -> list[dict]:
    """What the JSON says about the replay pages written."""
    infos = infos if isinstance(infos, list) else [infos]
    return [{"path": str(i.path), "size_bytes": i.size_bytes, "frames": i.frames,
             "fps": i.fps} for i in infos]


def model_options_from(args):
    from armlab.models.options import DEFAULT_GRAVITY, ModelOptions

    changes = {"hand": args.hand, "damping": args.damping,
               "gravity": DEFAULT_GRAVITY if args.gravity is None else args.gravity,
               "urdf": args.urdf, "base": args.base, "tip": args.tip}
    if args.no_spring:
        changes["spring"] = None
    return ModelOptions(**changes)


def emit(args, result: dict, text: str) -> None:
    """Print ``result`` as one JSON object (``--json``) or ``text``."""
    if getattr(args, "json", False):
        print(json.dumps(result, sort_keys=True, allow_nan=False, default=_json_default))
    else:
        print(text)


def _json_default(obj):
    import numpy as np

    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    raise TypeError(f"not JSON serializable: {type(obj).__name__}")


def build_parser() -> argparse.ArgumentParser:
    from armlab.commands import command_modules

    parser = _Parser(prog="armlab", description=__doc__.splitlines()[0].split(": ", 1)[1])
    from armlab import __version__

    parser.add_argument("--version", action="version", version=f"armlab {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    for module in command_modules():
        module.register(sub)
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
        keeps = getattr(args, "keeps_finished", False)
        with nullcontext() if keeps else result_set():
            return int(args.run(args) or 0)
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
