"""The command layer's shared pieces: the parser class whose errors are one line and
exit 2, number parsers for flags, the options several commands share (model, chain,
``--out``, ``--html``, ``--json``), the up-front output checks, and ``emit``.

Commands import from here, never from :mod:`armlab.cli` (which imports the commands):
the arrow between the two points one way.
"""

from __future__ import annotations

import argparse
import json
import math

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

    def _leaf(self) -> argparse.ArgumentParser:
        """The (sub)command parser the command line selects (the root parser reports
        unrecognized arguments for every subcommand)."""
        parser = self
        for tok in _Parser.argv:
            subs = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
            if subs and tok in subs[0].choices:
                parser = subs[0].choices[tok]
        return parser

    def _misspelt(self, message: str) -> str:
        """A flag this parser does not know, with the closest one it does, instead of
        what argparse says first (often "--delay is required" for ``--dealy 1``)."""
        import difflib

        parser = self._leaf()
        known = [o for o in parser._option_string_actions if o.startswith("--")]
        unknown = [tok.split("=", 1)[0] for tok in _Parser.argv
                   if tok.startswith("--") and tok.split("=", 1)[0] not in known]
        if not unknown or not known or parser._subparsers is not None:
            return message
        close = difflib.get_close_matches(unknown[0], known, n=1)
        if not close and "unrecognized arguments" in message:
            return message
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


def _float_at(what: str, ok):
    """An argparse type: a finite float for which ``ok(value)``, else ``must be what``."""
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            value = math.nan
        if not math.isfinite(value) or not ok(value):
            raise argparse.ArgumentTypeError(f"must be {what}, got {text!r}")
        return value

    parse.__name__ = what.replace(" ", "_")
    return parse


finite_float = _float_at("a finite number", lambda v: True)
positive_float = _float_at("a positive finite number", lambda v: v > 0)
nonnegative_float = _float_at("a finite number >= 0", lambda v: v >= 0)


def float_list(text: str) -> list[float]:
    """Comma-separated floats, e.g. ``0,0.5,-1``; NaN/inf are caught later by name."""
    try:
        return [float(t) for t in text.split(",") if t.strip() != ""]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"must be comma-separated numbers, got {text!r}") from None


def comma_names(text: str) -> tuple:
    """Comma-separated names, e.g. ``robust,seed``; blanks dropped (each command checks
    the names against its own list)."""
    return tuple(t.strip() for t in text.split(",") if t.strip())


def add_value_options(p: argparse.ArgumentParser, rows) -> None:
    """Options from a table, each ``default=None`` so that the experiment's own default
    applies when a flag is not given: ``rows`` of ``(flag, type, metavar, help)``, or
    ``(flag, type, metavar, help, extra)`` with ``extra`` more ``add_argument`` keywords
    (``dest``, ``choices``). A table keeps a command's many alike options as data."""
    for flag, kind, metavar, text, *extra in rows:
        p.add_argument(flag, type=kind, default=None, metavar=metavar, help=text,
                       **(extra[0] if extra else {}))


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
                        "recording; opens offline in a browser; missing folders on the "
                        "way are created)")


def check_outputs(args) -> None:
    """``--out`` and ``--html`` as given, checked before any work: one line naming the
    flag and the value when nothing can be written there."""
    from armlab.io import check_output_dir, check_output_file

    if getattr(args, "out", None) is not None:
        check_output_dir(args.out, "--out")
    if getattr(args, "html", None) is not None:
        check_output_file(args.html, "--html")


def check_html(args):
    """The ``--html`` path, checked before any work (one line naming it), or None."""
    if getattr(args, "html", None) is None:
        return None
    from armlab.figures.replay import check_html_path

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
