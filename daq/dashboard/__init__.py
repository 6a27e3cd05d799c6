"""The live Rerun dashboard of a run (modes spawn, save, serve, off) and its ``--rerun`` option.

rerun-sdk is imported only when a :class:`Dashboard` is used, so the command line starts fast.
"""

from typing import Any

from daq.dashboard.options import MODES, add_rerun_arguments, dashboard_from_args, parse_rerun_option

_LAZY = {
    "Dashboard": "daq.dashboard.dashboard",
    "LEVELS": "daq.dashboard.dashboard",
    "DashboardError": "daq.dashboard.errors",
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "LEVELS",
    "MODES",
    "Dashboard",
    "DashboardError",
    "add_rerun_arguments",
    "dashboard_from_args",
    "parse_rerun_option",
]
