"""The dashboard in a process of its own: the logger hands it each call and goes on at once.

Turning a batch of windows into Rerun's columns costs the logger's thread about 3.4 ms (bench P2's
stage breakdown: a third of a live batch's CPU, all of it under the GIL the receiver and the rig
need too). :class:`DashboardProcess` has the methods of :class:`~daq.dashboard.dashboard.Dashboard`;
each call goes down a pipe to a child process that owns the real dashboard (and imports rerun-sdk:
the logger's process does not). The child ignores Ctrl-C and SIGTERM (the logger handles them and
then closes the dashboard); if the logger dies, the child sees the pipe close and still finishes the
.rrd file. An error in the child (a full disk) or the child's death is a
:class:`~daq.dashboard.errors.DashboardError` at :meth:`DashboardProcess.close`; the calls before
it never raise, so the logger loses nothing it acquired.
"""

from __future__ import annotations

import contextlib
import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from multiprocessing.connection import Connection
from pathlib import Path
from typing import Any

import numpy as np

from daq.dashboard.errors import DashboardError
from daq.records import BusStatistics, WindowBatch
from model.errors import Lgp30Error

#: the messages of the child's reply: the dashboard was made, it could not be, it was closed
_READY, _FAILED, _CLOSED = "ready", "failed", "closed"
#: the calls that are not a dashboard method: make it, start stamping windows, close
_OPEN, _TIME_WINDOWS, _CLOSE = "open", "time_windows", "close"
#: the call the child merges when several wait
_LOG_WINDOWS = "log_windows"
#: the folder this package is in: first on the child's path, so that it runs this code
PACKAGE_ROOT = str(Path(__file__).resolve().parents[2])


def _portable(exc: BaseException, mode: str) -> Lgp30Error:
    """``exc`` as an error the parent can raise as it is: ours are kept, others become one line."""
    if isinstance(exc, Lgp30Error):
        return exc
    return DashboardError(f"--rerun {mode}: {type(exc).__name__}: {' '.join(str(exc).split())}")


def _failure(exc: BaseException, mode: str) -> DashboardError:
    """A failure after the start as the error a sink expects from ``close`` (it keeps the summary)."""
    error = _portable(exc, mode)
    return error if isinstance(error, DashboardError) else DashboardError(f"--rerun {mode}: {error}")


def _merged_calls(connection: Connection) -> Iterator[tuple[str, tuple, dict, int]]:
    """The calls as they arrive, as ``(name, args, kwargs, calls)``, until the socket closes.

    ``log_windows`` calls that are already waiting one after the other are merged into one of their
    windows joined (``calls`` of them): a child that fell behind catches up with one Rerun send per
    entity, not one per batch (the plots get the same rows; the read-out, which shows a batch's
    latest values, is shown once for the merged batch); one that keeps up takes each call at once.
    """
    waiting = None
    while True:
        if waiting is None:
            try:
                waiting = connection.recv()
            except EOFError:
                return
        (name, args, kwargs), waiting = waiting, None
        if name != _LOG_WINDOWS:
            yield name, args, kwargs, 1
            continue
        batches = [args[0]]
        while waiting is None and connection.poll():
            try:
                waiting = connection.recv()
            except EOFError:
                break
            if waiting[0] == _LOG_WINDOWS:
                batches.append(waiting[1][0])
                waiting = None
        yield name, (WindowBatch.concat(batches),), kwargs, len(batches)


def serve_on(fd: int) -> None:
    """The child's loop on the socket ``fd``: make the dashboard the first message asks for, run
    each call that arrives, close it on ``close`` or when the socket closes (the logger is gone).

    Parameters
    ----------
    fd : int
        The child's end of the socket pair.
    """
    connection = Connection(fd)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    from daq.dashboard.dashboard import Dashboard

    _, (mode, path, options), _ = connection.recv()
    try:
        dashboard = Dashboard(mode, path, **options)
    except Exception as exc:  # every failure goes back to the parent, which raises it
        connection.send((_FAILED, _portable(exc, mode)))
        return
    connection.send((_READY, dashboard.url))
    failure: DashboardError | None = None
    shown_ns: list[int] | None = None
    for name, args, kwargs, calls in _merged_calls(connection):  # until EOF: the logger is gone
        if name == _CLOSE:
            break
        if name == _TIME_WINDOWS:
            shown_ns = []
        elif failure is None:
            try:
                getattr(dashboard, name)(*args, **kwargs)
            except Exception as exc:  # reported at close; the logger goes on
                failure = _failure(exc, mode)
            if shown_ns is not None and name == _LOG_WINDOWS:
                shown_ns += [time.perf_counter_ns()] * calls
    try:
        dashboard.close()
    except Exception as exc:
        failure = failure or _failure(exc, mode)
    with contextlib.suppress(OSError):  # the logger may be gone
        connection.send((_CLOSED, failure, shown_ns))


class DashboardProcess:
    """A :class:`~daq.dashboard.dashboard.Dashboard` made and fed in a child process.

    Takes the arguments of ``Dashboard``. The child is a fresh interpreter (this Python, this
    environment as it is now, this package first on its path) that talks over a socket pair; it has
    made the dashboard before this returns.

    Parameters
    ----------
    mode : str
        ``spawn``, ``save``, ``serve`` or ``off``.
    path : str or os.PathLike, optional
        The .rrd file of ``save``.
    **options
        The keyword arguments of ``Dashboard``.

    Attributes
    ----------
    url : str or None
        The web viewer's address (``serve``).
    windows_shown_ns : list of int or None
        After :meth:`close`, if :meth:`time_windows` was called: per ``log_windows`` call since, the
        instant the child had handed its windows to Rerun [``time.perf_counter_ns``, the same clock in
        every process].

    Raises
    ------
    model.errors.ParameterError
        For bad arguments (as ``Dashboard``).
    DashboardError
        If the dashboard cannot be made (as ``Dashboard``), or the child cannot start.
    """

    def __init__(self, mode: str, path: str | os.PathLike[str] | None = None, **options: Any) -> None:
        self.mode = mode
        self.path = None if path is None else os.fspath(path)
        self.windows_shown_ns: list[int] | None = None
        ours, theirs = socket.socketpair()
        self._connection = Connection(ours.detach())
        environment = dict(os.environ)
        search_path = [PACKAGE_ROOT, os.environ.get("PYTHONPATH")]
        environment["PYTHONPATH"] = os.pathsep.join(filter(None, search_path))
        command = [sys.executable, "-c", f"from {__name__} import serve_on; serve_on({theirs.fileno()})"]
        try:
            self._process = subprocess.Popen(command, pass_fds=[theirs.fileno()], env=environment)
        except OSError as exc:
            self._connection.close()
            raise DashboardError(f"--rerun {mode}: cannot start the dashboard process: {exc}") from None
        finally:
            theirs.close()
        #: False once a call could not reach the child (it ended)
        self._reachable = True
        self._call(_OPEN, mode, self.path, options)
        kind, value = self._reply()
        if kind == _FAILED:
            self._end()
            raise value
        self.url: str | None = value

    def _reply(self) -> tuple[Any, ...]:
        try:
            return self._connection.recv()
        except (EOFError, OSError):
            self._end()
            raise DashboardError(
                f"--rerun {self.mode}: the dashboard process ended (exit status {self._process.returncode})"
            ) from None

    def _end(self) -> None:
        self._connection.close()
        self._process.wait()

    def _call(self, name: str, *args: object, **kwargs: object) -> None:
        if self._reachable and not self._connection.closed:
            try:
                self._connection.send((name, args, kwargs))
            except OSError:  # the child died: said at close, the logger goes on
                self._reachable = False

    def time_windows(self) -> None:
        """From now on, stamp each ``log_windows`` call when the child has done it (bench P2)."""
        self._call(_TIME_WINDOWS)

    def log_windows(self, batch: WindowBatch) -> None:
        """:meth:`Dashboard.log_windows <daq.dashboard.dashboard.Dashboard.log_windows>`, in the child.

        Parameters
        ----------
        batch : daq.records.WindowBatch
            The windows.
        """
        self._call(_LOG_WINDOWS, batch)

    def log_signal(self, entity: str, t_ns: np.ndarray, values: np.ndarray) -> None:
        """:meth:`Dashboard.log_signal <daq.dashboard.dashboard.Dashboard.log_signal>`, in the child.

        Parameters
        ----------
        entity : str
            The signal's entity path.
        t_ns : numpy.ndarray
            Its times [ns on the ``sim_time`` timeline].
        values : numpy.ndarray
            Its values, one per time.
        """
        self._call("log_signal", entity, t_ns, values)

    def log_bus_stats(self, t_ns: int, stats: BusStatistics, *, bus_load: float | None = None) -> None:
        """:meth:`Dashboard.log_bus_stats <daq.dashboard.dashboard.Dashboard.log_bus_stats>`, in the
        child.

        Parameters
        ----------
        t_ns : int
            The snapshot's instant [ns on the ``sim_time`` timeline].
        stats : daq.records.BusStatistics
            The totals.
        bus_load : float, optional
            The bus load since the previous snapshot [-].
        """
        self._call("log_bus_stats", t_ns, stats, bus_load=bus_load)

    def log_event(self, t_ns: int, text: str, level: str = "INFO") -> None:
        """:meth:`Dashboard.log_event <daq.dashboard.dashboard.Dashboard.log_event>`, in the child.

        Parameters
        ----------
        t_ns : int
            Its time [ns on the ``sim_time`` timeline].
        text : str
            What happened.
        level : str, optional
            One of :data:`daq.dashboard.LEVELS`.
        """
        self._call("log_event", t_ns, text, level)

    def log_model_curve(self, slip: np.ndarray, force_n: np.ndarray, *, which: str = "surveyed") -> None:
        """:meth:`Dashboard.log_model_curve <daq.dashboard.dashboard.Dashboard.log_model_curve>`, in
        the child.

        Parameters
        ----------
        slip : numpy.ndarray
            Slips [-].
        force_n : numpy.ndarray
            Tractive force at each slip [N].
        which : str, optional
            ``"surveyed"`` or ``"identified"``.
        """
        self._call("log_model_curve", slip, force_n, which=which)

    def close(self) -> None:
        """Close the dashboard in the child and wait for it to end; idempotent.

        Raises
        ------
        DashboardError
            If a call or the close failed in the child (a full disk under ``save``), or it died.
        """
        if self._connection.closed:
            return
        self._call(_CLOSE)
        try:
            _, failure, self.windows_shown_ns = self._reply()
        finally:
            self._end()
        if failure is not None:
            raise failure
