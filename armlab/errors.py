"""Errors that armlab reports to its users as one line, never as a traceback."""


class ArmlabInputError(ValueError):
    """Bad input from a user: the message is one line and names the bad value.

    The ``armlab`` command prints it as ``armlab: error: <message>`` and exits with
    status 2.
    """

    def __init__(self, message: str):
        super().__init__(" ".join(str(message).split()))
