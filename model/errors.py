"""Error types shared by every package of lgp30-daq.

Every error a user can cause (a bad parameter, a malformed file, an unknown
interface) is an :class:`Lgp30Error`. The command line prints its message on
one line and exits with :attr:`Lgp30Error.exit_code`, never with a traceback.
"""


class Lgp30Error(Exception):
    """Base of the errors that the command line reports on one line."""

    #: exit status of the command line for this error
    exit_code: int = 2


class ParameterError(Lgp30Error, ValueError):
    """An impossible or unknown parameter; the message names it and its value."""
