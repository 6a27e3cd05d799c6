"""The dashboard's error, importable without loading rerun-sdk."""

from model.errors import Lgp30Error


class DashboardError(Lgp30Error):
    """The Rerun viewer or server could not be started (no display, no executable, port taken)."""
