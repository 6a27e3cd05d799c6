"""The ``--rerun spawn|save PATH|serve|off`` option shared by the subcommands that log a run."""

from __future__ import annotations

import argparse
import os
import sys
from typing import TYPE_CHECKING

from model.errors import ParameterError

#: default length of the dashboard plots' trailing time window [s]
DEFAULT_WINDOW_S = 60.0

if TYPE_CHECKING:
    from daq.dashboard.process import DashboardProcess

#: the ``--rerun`` modes
MODES = ("spawn", "save", "serve", "off")


def add_rerun_arguments(parser: argparse.ArgumentParser, *, default: str = "off") -> None:
    """Add ``--rerun MODE [PATH]`` and ``--rerun-bind ADDRESS`` to ``parser``.

    The values are checked by :func:`dashboard_from_args` (a :class:`ParameterError` there ends as
    one line on stderr, exit status 2).

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The subcommand's parser.
    default : str, optional
        The ``--rerun`` mode without the option.
    """
    group = parser.add_argument_group("Rerun dashboard")
    group.add_argument(
        "--rerun",
        nargs="+",
        default=[default],
        metavar="MODE",
        help=f"Rerun: spawn (a viewer), save PATH (.rrd), serve (web viewer) or off (default {default})",
    )
    group.add_argument(
        "--rerun-window",
        type=float,
        default=DEFAULT_WINDOW_S,
        metavar="S",
        help=f"length of the plots' trailing time window [s] (default {DEFAULT_WINDOW_S:g})",
    )
    group.add_argument(
        "--rerun-bind",
        default="127.0.0.1",
        metavar="ADDRESS",
        help="address 'serve' listens on (default 127.0.0.1, this machine only; 0.0.0.0 = every interface)",
    )


def split_rerun_words(values: list[str]) -> tuple[list[str], list[str]]:
    """The words of ``--rerun`` that belong to it, and those after them.

    The words after MODE (and PATH after ``save``) are those argparse hands to ``--rerun`` too when a
    positional follows it (``lgp30 analyze --rerun save x.rrd FILE``).

    Parameters
    ----------
    values : list of str
        The words argparse gave ``--rerun``.

    Returns
    -------
    own : list of str
        MODE, and PATH after ``save``.
    rest : list of str
        The words after them.
    """
    taken = 2 if values[:1] == ["save"] else 1
    return values[:taken], values[taken:]


def parse_rerun_option(
    values: list[str], default_save_path: str | os.PathLike[str] | None = None
) -> tuple[str, str | None]:
    """``(mode, path)`` from the words of ``--rerun``; ``save`` without PATH uses ``default_save_path``.

    Parameters
    ----------
    values : list of str
        The words of ``--rerun``.
    default_save_path : str or os.PathLike, optional
        The .rrd file of ``save`` without PATH.

    Returns
    -------
    mode : str
        One of ``MODES``.
    path : str or None
        The .rrd file of ``save``, else None.

    Raises
    ------
    model.errors.ParameterError
        For an unknown mode, or a PATH missing from ``save`` or given to another mode.
    """
    mode, *rest = values
    if mode not in MODES:
        raise ParameterError(f"--rerun: unknown mode {mode!r} (expected one of {', '.join(MODES)})")
    if mode == "save":
        if len(rest) > 1:
            raise ParameterError(f"--rerun save: takes one PATH, got {rest!r}")
        path = rest[0] if rest else default_save_path
        if path is None:
            raise ParameterError("--rerun save: needs a PATH for the .rrd file")
        return mode, os.fspath(path)
    if rest:
        raise ParameterError(f"--rerun {mode}: takes no PATH, got {rest!r}")
    return mode, None


def dashboard_from_args(
    args: argparse.Namespace,
    default_save_path: str | os.PathLike[str] | None = None,
    *,
    recording_name: str = "lgp30 run",
    path_length_m: float | None = None,
) -> DashboardProcess:
    """The dashboard the options of :func:`add_rerun_arguments` ask for, in a process of its own.

    ``run --rerun save`` without a PATH writes ``default_save_path`` and says so on stderr.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options (``rerun``, ``rerun_bind``, ``rerun_window``).
    default_save_path : str or os.PathLike, optional
        The .rrd file of ``save`` without PATH.
    recording_name : str, optional
        Name of the Rerun recording.
    path_length_m : float, optional
        Length of the test path [m], for the path progress.

    Returns
    -------
    daq.dashboard.process.DashboardProcess
        The dashboard (a :class:`~daq.dashboard.dashboard.Dashboard` in a child process).
    """
    from daq.dashboard.process import DashboardProcess

    mode, path = parse_rerun_option(args.rerun, default_save_path)
    if mode == "save" and len(args.rerun) == 1:
        print(f"rerun: dashboard saved to {path}", file=sys.stderr)
    return DashboardProcess(
        mode,
        path,
        recording_name=recording_name,
        bind=args.rerun_bind,
        window_s=args.rerun_window,
        path_length_m=path_length_m,
    )
