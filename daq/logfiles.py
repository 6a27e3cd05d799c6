"""Frame batches of CAN log files: ASAM MDF 4 through asammdf, python-can's formats through ``can.LogReader``.

Which files are logs is python-can's own table, ``can.io.player.MESSAGE_READERS`` (``.asc .blf .csv
.db .log .mf4 .trc``). MDF is read as whole channel-group arrays (:mod:`daq.mdfio`), not message by
message. Times are absolute, as in the MCAP of the same frames, because the logger's windows are
fixed periods of absolute frame time: python-can's ASC writer stores times relative to the first
frame (its reader returns them from 0, so the windows would cut the run at other instants), so an
ASC's times are put back on the clock of its ``Begin Triggerblock`` line (whole milliseconds: the
first frame's sub-millisecond part is not in the file).
"""

from __future__ import annotations

import calendar
import os
import re
from collections.abc import Iterator, Sequence
from datetime import UTC, datetime
from pathlib import Path

import can
import can.io.player
import numpy as np

from bridge.frames import FrameBatch, frames_from_messages
from daq.mdfio import is_mdf, read_mdf_frames
from model.errors import ParameterError

#: the ASC header line with the first frame's wall-clock time (python-can writes the milliseconds
#: unpadded, Vector three digits: either way they are whole milliseconds)
_TRIGGER_BLOCK = re.compile(
    r"^begin\s+triggerblock\s+\w+\s+(?P<month>\w+)\s+(?P<day>\d+)\s+(?P<hour>\d+):(?P<minute>\d+):"
    r"(?P<second>\d+)(?:\.(?P<ms>\d+))?\s+(?:(?P<ampm>am|pm)\s+)?(?P<year>\d{4})\s*$",
    re.IGNORECASE,
)
_MONTHS = {
    name: number
    for number, names in enumerate(
        [
            ["jan"],
            ["feb"],
            ["mar", "mär"],
            ["apr"],
            ["may", "mai"],
            ["jun"],
            ["jul"],
            ["aug"],
            ["sep"],
            ["oct", "okt"],
            ["nov"],
            ["dec", "dez"],
        ],
        start=1,
    )
    for name in names
}
#: lines of an ASC header searched for the trigger block
_ASC_HEADER_LINES = 50


def is_can_log(path: str | os.PathLike[str]) -> bool:
    """Whether ``path`` is a CAN log format by its suffix (python-can's readers, or MDF), not MCAP.

    ``.mcap`` is excluded: python-can's table holds it once our own plug-in has been loaded.

    Parameters
    ----------
    path : path-like
        The file; only its suffix is looked at.

    Returns
    -------
    bool
        True for MDF and python-can's log formats, False otherwise.
    """
    suffix = Path(path).suffix.lower()
    return is_mdf(path) or (suffix in can.io.player.MESSAGE_READERS and suffix != ".mcap")


def log_batches(
    path: str | os.PathLike[str], batch_frames: int, channels: Sequence[str] | None = None
) -> Iterator[FrameBatch]:
    """The frames of a CAN log in batches, at absolute times (as in the MCAP of the same frames).

    Parameters
    ----------
    path : path-like
        The log file (MDF 4 or a python-can format).
    batch_frames : int
        Frames per batch (the last may have fewer).
    channels : sequence of str, optional
        An MDF file's bus channels to keep (default: all).

    Yields
    ------
    bridge.frames.FrameBatch
        The next batch of frames; an ASC file's times are shifted to its ``Begin Triggerblock`` time.

    Raises
    ------
    model.errors.ParameterError
        If python-can cannot read the file.
    """
    if is_mdf(path):
        yield from read_mdf_frames(path).batches(batch_frames, None if channels is None else set(channels))
        return
    offset_ns = asc_start_ns(path) if Path(path).suffix.lower() == ".asc" else 0
    try:
        reader = can.LogReader(os.fspath(path))
    except ValueError as exc:
        raise ParameterError(f"{path}: {exc}") from None
    pending: list[can.Message] = []
    with reader:
        for message in reader:
            pending.append(message)
            if len(pending) >= batch_frames:
                yield _shifted(frames_from_messages(pending), offset_ns)
                pending = []
    if pending:
        yield _shifted(frames_from_messages(pending), offset_ns)


def asc_start_ns(path: str | os.PathLike[str]) -> int:
    """The ``Begin Triggerblock`` time of an ASC file [ns since the epoch]; 0 if it has none.

    The time is local wall-clock time, as python-can's and Vector's writers put it.

    Parameters
    ----------
    path : path-like
        The ASC file; the trigger block is looked for in its first 50 lines.

    Returns
    -------
    int
        The start time [ns since the epoch], whole milliseconds; 0 if the header has no trigger block.
    """
    with open(path, encoding="utf-8", errors="replace") as file:
        for _, line in zip(range(_ASC_HEADER_LINES), file, strict=False):
            match = _TRIGGER_BLOCK.match(line.strip())
            if match:
                return _local_time_ns(match, path)
    return 0


def _local_time_ns(match: re.Match[str], path: str | os.PathLike[str]) -> int:
    month = _MONTHS.get(match["month"].lower())
    hour = int(match["hour"])
    if match["ampm"]:
        hour = hour % 12 + (12 if match["ampm"].lower() == "pm" else 0)
    try:
        if month is None:
            raise ValueError(f"unknown month {match['month']!r}")
        local = datetime(
            int(match["year"]), month, int(match["day"]), hour, int(match["minute"]), int(match["second"])
        )
    except ValueError as exc:
        raise ParameterError(
            f"{path}: Begin Triggerblock time {match.group(0)!r} is not a date ({exc})"
        ) from None
    utc = local.astimezone(UTC)
    return calendar.timegm(utc.timetuple()) * 1_000_000_000 + int(match["ms"] or 0) * 1_000_000


def _shifted(frames: FrameBatch, offset_ns: int) -> FrameBatch:
    if not offset_ns:
        return frames
    fields = {f: getattr(frames, f) for f in FrameBatch.__dataclass_fields__}
    return FrameBatch(**{**fields, "t_ns": frames.t_ns + np.int64(offset_ns)})
