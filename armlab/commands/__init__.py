"""Subcommands of the ``armlab`` command, one module each.

A module here that defines ``register(subparsers)`` is a subcommand: it adds its
parser and sets ``run=`` as the parser's default. Adding a command is adding a file.
"""

from __future__ import annotations

import importlib
import pkgutil


def command_modules():
    """The subcommand modules, in alphabetical order."""
    mods = []
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
        mod = importlib.import_module(f"{__name__}.{info.name}")
        if hasattr(mod, "register"):
            mods.append(mod)
    return mods
