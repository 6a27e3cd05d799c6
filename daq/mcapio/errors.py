"""Errors of the MCAP recorder and reader."""

from model.errors import Lgp30Error


class RecordingError(Lgp30Error):
    """A recording cannot be written (disk full, I/O error) or is not an MCAP file at all."""
