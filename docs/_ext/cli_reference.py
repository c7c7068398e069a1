"""The ``armlab`` command-line reference, generated from the argparse parsers.

``.. armlab-cli::`` walks :func:`armlab.cli.build_parser` -- the parser the command
itself runs -- and writes one section per command and subcommand: its help, its usage
line as argparse prints it, and a table of its arguments (flags, metavar, help with
``%(default)s`` expanded, default, choices). Nothing is written by hand, so the page
cannot drift from the flags. Help texts are inserted as plain text (never parsed as
reST), so a ``*`` or a backtick in a help string cannot break the build.
"""

from __future__ import annotations

import argparse

from docutils import nodes
from docutils.parsers.rst import Directive, directives


def _subparsers(parser: argparse.ArgumentParser):
    """(name, help, subparser) for each subcommand of ``parser``, in order."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            helps = {a.dest: a.help for a in action._choices_actions}
            for name, sub in action.choices.items():
                help_ = helps.get(name)
                if help_ == argparse.SUPPRESS:
                    continue
                yield name, help_, sub


def _arguments(parser: argparse.ArgumentParser):
    """The actions worth a row: everything but -h and the subcommand slot."""
    for action in parser._actions:
        if isinstance(action, (argparse._HelpAction, argparse._SubParsersAction)):
            continue
        if action.help == argparse.SUPPRESS:
            continue
        yield action


def _inline(s: str) -> list[nodes.Node]:
    """Plain text, except that ````x```` (as the docstrings write code) is literal."""
    out = []
    for i, part in enumerate(s.split("``")):
        if part:
            out.append(nodes.literal(part, part) if i % 2 else nodes.Text(part))
    return out


def _text(s: str) -> nodes.Node:
    return nodes.paragraph("", "", *_inline(s))


def _sentence(*parts: str) -> str:
    """Join help fragments into sentences: "a" + "Required." -> "a. Required."."""
    out = ""
    for p in parts:
        if not p:
            continue
        if out and not out.rstrip().endswith((".", ")", ":", "!", "?")):
            out = out.rstrip() + "."
        out = f"{out} {p}" if out else p
    return out


def _literal(s: str) -> nodes.Node:
    return nodes.literal(s, s)


def _argument_table(parser: argparse.ArgumentParser) -> nodes.Node | None:
    rows = list(_arguments(parser))
    if not rows:
        return None
    formatter = parser._get_formatter()
    table = nodes.table(classes=["armlab-cli-args"])
    group = nodes.tgroup(cols=3)
    table += group
    for width in (30, 55, 15):
        group += nodes.colspec(colwidth=width)
    head = nodes.thead()
    group += head
    head += _row(["argument", "meaning", "default"], header=True)
    body = nodes.tbody()
    group += body
    for action in rows:
        if action.option_strings:
            flags = ", ".join(action.option_strings)
            if action.nargs != 0:
                flags += " " + formatter._format_args(
                    action, formatter._get_default_metavar_for_optional(action))
        else:
            flags = formatter._format_args(
                action, formatter._get_default_metavar_for_positional(action))
        meaning = formatter._expand_help(action) if action.help else ""
        # argparse shows the choices as {a,b} unless a metavar hides them
        if (action.choices is not None and action.metavar is not None
                and not isinstance(action.choices, dict)):
            meaning = _sentence(meaning, "One of: " + ", ".join(str(c) for c in action.choices)
                                + ".")
        if action.required and action.option_strings:
            meaning = _sentence(meaning, "Required.")
        default = action.default
        if action.nargs == 0 or default in (None, argparse.SUPPRESS) or not action.option_strings:
            default_cell = ""
        else:
            default_cell = str(default)
        body += _row([flags, meaning, default_cell], literal=(0, 2))
    return table


def _row(cells, header=False, literal=()):
    row = nodes.row()
    for i, cell in enumerate(cells):
        entry = nodes.entry()
        if header or i not in literal or not cell:
            entry += _text(cell)
        else:
            entry += nodes.paragraph("", "", _literal(cell))
        row += entry
    return row


def _section(prog: str, help_: str | None, parser: argparse.ArgumentParser,
             state) -> nodes.section:
    section = nodes.section()
    section["names"].append(nodes.fully_normalize_name(prog))
    section += nodes.title(prog, "", _literal(prog))
    summary = help_ or parser.description
    if summary:
        section += _text(summary)
    if parser.description and help_ and parser.description != help_:
        section += _text(parser.description)
    usage = parser.format_usage().strip()
    block = nodes.literal_block(usage, usage)
    block["language"] = "text"
    section += block
    table = _argument_table(parser)
    if table is not None:
        section += table
    if parser.epilog:
        section += _text(parser.epilog)
    for name, sub_help, sub in _subparsers(parser):
        section += _section(f"{prog} {name}", sub_help, sub, state)
    state.document.note_implicit_target(section, section)
    return section


class ArmlabCli(Directive):
    """``.. armlab-cli::`` -- the whole command tree; ``:prog:`` names one subtree
    (e.g. ``armlab delay``)."""

    has_content = False
    option_spec = {"prog": directives.unchanged}

    def run(self):
        from armlab.cli import build_parser

        parser = build_parser()
        prog = self.options.get("prog", "armlab").split()
        help_ = None
        for name in prog[1:]:
            subs = {n: (h, p) for n, h, p in _subparsers(parser)}
            if name not in subs:
                raise self.error(f"armlab has no subcommand {name!r}")
            help_, parser = subs[name]
        return [_section(" ".join(prog), help_, parser, self.state)]


def setup(app):
    app.add_directive("armlab-cli", ArmlabCli)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
