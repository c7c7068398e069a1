"""Docstrings write maths in plain text: ``|x|`` is an absolute value, not reST.

armlab's docstrings are read in a terminal as often as on the site, so they write
norms and absolute values as ``|e|``, ``|q_des - q|``, ``|tau|_inf``. In reST a pair
of bars is a substitution reference, which the build would reject. This
``autodoc-process-docstring`` hook escapes every bar outside inline literals,
literal blocks (after ``::``) and doctest lines, so the text renders as written. The
package defines no substitutions and uses no grid tables or line blocks in its
docstrings (a grid-table-looking line is left alone).
"""

from __future__ import annotations

import re

_LITERAL = re.compile(r"(``.+?``)")


def _indent(line: str) -> int:
    return len(line) - len(line.lstrip())


def escape_bars(lines: list[str]) -> None:
    """Escape ``|`` in place, outside literals."""
    literal_indent = None  # indentation of the paragraph that opened a literal block
    for i, line in enumerate(lines):
        stripped = line.strip()
        if literal_indent is not None:
            if not stripped or _indent(line) > literal_indent:
                continue
            literal_indent = None
        if stripped.startswith(">>>") or stripped.startswith("..."):
            continue
        if stripped.startswith(("+-", "+=")) or (stripped.startswith("|") and stripped.endswith("|")
                                                 and stripped.count("|") > 2):
            continue
        if "|" in line:
            parts = _LITERAL.split(line)
            lines[i] = "".join(p if p.startswith("``") and p.endswith("``") and len(p) > 3
                               else re.sub(r"(?<!\\)\|", r"\\|", p) for p in parts)
        if stripped.endswith("::"):
            literal_indent = _indent(line)


def _process(app, what, name, obj, options, lines):
    escape_bars(lines)


def setup(app):
    # after napoleon (priority 500) has turned the Google sections into reST
    app.connect("autodoc-process-docstring", _process, priority=600)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
