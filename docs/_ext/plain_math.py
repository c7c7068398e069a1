"""Docstrings write plain text: ``|x|`` is an absolute value, ``Label: text`` a sentence.

armlab's docstrings are read in a terminal as often as on the site, so they write
norms and absolute values as ``|e|``, ``|q_des - q|``, ``|tau|_inf``. In reST a pair
of bars is a substitution reference, which the build would reject. This
``autodoc-process-docstring`` hook escapes every bar outside inline literals,
literal blocks (after ``::``) and doctest lines, so the text renders as written. The
package defines no substitutions and uses no grid tables or line blocks in its
docstrings (a grid-table-looking line is left alone).

Napoleon reads the first line of an attribute's, a constant's or a property's
docstring as ``type: description``; armlab writes sentences there ("Divergence bounds:
..."). A second hook puts such a line back together unless the part before the colon
is a type expression whose names exist (``float``, ``list[str]``, ``ModelOptions``).
"""

from __future__ import annotations

import builtins
import importlib
import re
import typing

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


_TYPE_CHARS = re.compile(r"^[\w.\[\], |]+$")
_NAME = re.compile(r"[A-Za-z_][\w.]*")


def _namespace(dotted: str):
    """The module holding object ``dotted`` (longest importable prefix)."""
    parts = dotted.split(".")
    for i in range(len(parts) - 1, 0, -1):
        try:
            return importlib.import_module(".".join(parts[:i]))
        except ImportError:
            continue
    return None


def _is_type(text: str, name: str) -> bool:
    if not _TYPE_CHARS.match(text):
        return False
    mod = _namespace(name)
    for token in _NAME.findall(text):
        head = token.split(".")[0]
        if head in ("None",) or hasattr(builtins, head) or hasattr(typing, head):
            continue
        if mod is not None and hasattr(mod, head):
            continue
        try:
            importlib.import_module(head)
        except ImportError:
            return False
    return True


def rejoin_sentence(lines: list[str], name: str) -> None:
    """Undo napoleon's ``type: description`` split of a sentence, in place."""
    for i, line in enumerate(lines):
        if line.startswith(":type: "):
            text = line[len(":type: "):].strip()
            if _is_type(text, name):
                return
            del lines[i]
            if i > 0 and not lines[i - 1].strip():
                del lines[i - 1]
            for k, first in enumerate(lines):
                if first.strip():
                    lines[k] = f"{text}: {first.lstrip()}"
                    break
            else:
                lines.insert(0, text)
            return


def _process(app, what, name, obj, options, lines):
    if what in ("attribute", "data", "property"):
        rejoin_sentence(lines, name)
    escape_bars(lines)


def setup(app):
    # after napoleon (priority 500) has turned the Google sections into reST
    app.connect("autodoc-process-docstring", _process, priority=600)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
