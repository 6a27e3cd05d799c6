"""The live Rerun dashboard of a run (modes spawn, save, serve, off) and its ``--rerun`` option."""

from daq.dashboard.dashboard import LEVELS, MODES, Dashboard
from daq.dashboard.options import add_rerun_arguments, dashboard_from_args, parse_rerun_option
from daq.dashboard.viewer import DashboardError

__all__ = [
    "LEVELS",
    "MODES",
    "Dashboard",
    "DashboardError",
    "add_rerun_arguments",
    "dashboard_from_args",
    "parse_rerun_option",
]
