"""A status line on the terminal while a live command runs (``run``, ``log``, ``emulate``).

One line, rewritten in place at most once per second of wall time, cleared at the end. Shown only
when stdout and stderr are terminals and no ``--json`` was asked for: piped or scripted use sees
nothing extra.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from typing import TextIO

import numpy as np

from bridge.batch_decode import DecodedBatch
from bridge.frames import BusStatistics, FrameBatch
from daq.dashboard.readout import latest
from daq.pipeline import Sink
from daq.records import WindowBatch

#: Wall seconds between two updates of the line.
INTERVAL_S = 1.0


def status_wanted(as_json: bool) -> bool:
    """Whether to show a status line: stdout and stderr on a terminal, no ``--json``.

    Parameters
    ----------
    as_json : bool
        Whether ``--json`` was asked for.

    Returns
    -------
    bool
        True to show the line.
    """
    return not as_json and sys.stdout.isatty() and sys.stderr.isatty()


class StatusLine:
    r"""A line on ``stream`` rewritten (``\r``) at most every ``interval_s`` wall seconds.

    Parameters
    ----------
    stream : typing.TextIO, optional
        Where the line goes (default: stderr).
    interval_s : float, optional
        Least wall time between two updates [s].
    clock : callable, optional
        Wall clock [s] (default: ``time.monotonic``).
    """

    def __init__(
        self,
        stream: TextIO | None = None,
        interval_s: float = INTERVAL_S,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.stream = stream or sys.stderr
        self.interval_s = interval_s
        self._clock = clock
        self._next = clock()
        self._width = 0

    def update(self, text: Callable[[], str]) -> None:
        """Write ``text()`` if the line is due (``text`` is not called otherwise).

        Parameters
        ----------
        text : callable
            Returns the line.
        """
        now = self._clock()
        if now < self._next:
            return
        self._next = now + self.interval_s
        line = text()
        self.stream.write("\r" + line.ljust(self._width))
        self.stream.flush()
        self._width = len(line)

    def close(self) -> None:
        """Clear the line."""
        if self._width:
            self.stream.write("\r" + " " * self._width + "\r")
            self.stream.flush()
            self._width = 0


class StatusSink(Sink):
    """A pipeline sink that shows distance, speed, slip, force, frames and lost on a :class:`StatusLine`.

    Events and refits of the identification it ignores.

    Parameters
    ----------
    line : StatusLine, optional
        The line (default: ``StatusLine()`` on stderr).
    """

    def __init__(self, line: StatusLine | None = None) -> None:
        self.line = line or StatusLine()
        self._text = "waiting for frames"
        self._frames = self._lost = 0

    def write_frames(self, frames: FrameBatch, decoded: DecodedBatch) -> None:
        """Count the frames received.

        Parameters
        ----------
        frames : bridge.frames.FrameBatch
            The frames.
        decoded : bridge.batch_decode.DecodedBatch
            The pipeline's decode of them (not used).
        """
        self._frames += len(frames)

    def write_windows(self, windows: WindowBatch) -> None:
        """Take the latest distance, speed, slip and force, and update the line if it is due.

        Parameters
        ----------
        windows : daq.records.WindowBatch
            The windows.
        """
        distance, speed = latest(windows.distance_m), latest(windows.v_true_mps)
        slip = latest(windows.slip, windows.slip_valid)
        force = latest(windows.tractive_force_n, windows.force_valid)
        self._text = " | ".join(
            (
                _value(distance, 1.0, "{:.1f} m"),
                _value(speed, 3.6, "{:.1f} km/h"),
                "slip " + _value(slip, 100.0, "{:.1f} %"),
                "F " + _value(force, 1e-3, "{:.2f} kN"),
            )
        )
        self.line.update(self.text)

    def write_bus_stats(self, t_ns: int, stats: BusStatistics) -> None:
        """Take the frames lost so far.

        Parameters
        ----------
        t_ns : int
            The snapshot's instant [ns of frame time] (not used).
        stats : bridge.frames.BusStatistics
            The totals.
        """
        self._lost = int(stats.lost_total)

    def poll(self) -> None:
        """Update the line if it is due."""
        self.line.update(self.text)

    def close(self) -> None:
        """Clear the line."""
        self.line.close()

    def text(self) -> str:
        """The current line.

        Returns
        -------
        str
            Distance, speed, slip, force, frames and lost, separated by ``|``.
        """
        return f"{self._text} | {self._frames} frames | {self._lost} lost"


def _value(value: float | None, scale: float, spec: str) -> str:
    return "—" if value is None or not np.isfinite(value) else spec.format(value * scale)
