"""Errors of the bus side: the DBC, the codec and the bus interfaces.

All are :class:`model.errors.Lgp30Error`, so the command line reports them on one line (exit 2).
"""

from model.errors import Lgp30Error


class DbcError(Lgp30Error):
    """The DBC uses a feature the codec does not support (big-endian, float, multiplexed signals)."""


class EncodeError(Lgp30Error, ValueError):
    """A value cannot be encoded: unknown or missing signal, non-numeric, or outside the DBC's range."""


class BusError(Lgp30Error):
    """A CAN interface cannot be opened or has gone away (unknown, no device, down, no permission)."""
