"""Subcommands of the ``armlab`` command, one module each."""
