"""CAN frames of an ASAM MDF 4 bus logging file, read as whole channel-group arrays (no per-frame work).

The layout is the ASAM MDF 4 bus logging one that CANedge, python-can's ``MF4Writer`` and asammdf
write: channel groups whose acquisition source is a CAN bus, holding a structure channel
``CAN_DataFrame`` (or ``CAN_RemoteFrame``, ``CAN_ErrorFrame``) with members ``.ID``, ``.IDE``,
``.DLC``, ``.DataLength``, ``.DataBytes`` and ``.BusChannel``.

Times: the header's start (integer ns since the epoch, UTC) plus each record's float64 time [s]
relative to it, rounded to the ns. That is ns-exact for writers that keep relative times small
(CANedge, asammdf, ``lgp30 export``): float64 seconds resolve better than 1 ns below about 10^6 s.
python-can's ``MF4Writer`` derives relative times from float epoch seconds, which are themselves
quantized to 2^-22 s (0.24 µs) at today's epoch, so its files are exact to that.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from bridge.frames import MAX_CLASSIC_DLC, FrameBatch
from daq.mdfio.library import open_mdf
from model.errors import ParameterError

#: suffixes read as MDF (``.mf4``; ``.mdf`` for MDF 4 files named the older way)
MDF_SUFFIXES = (".mf4", ".mdf")
#: the structure channels of CAN bus logging, and the frame kind each holds
_FRAME_CHANNELS = {"CAN_DataFrame": "data", "CAN_RemoteFrame": "remote", "CAN_ErrorFrame": "error"}
#: bit 31 of an MDF ``.ID`` flags a 29-bit identifier where a file has no ``.IDE`` member
_EXTENDED_FLAG = 0x8000_0000
_ID_MASK = 0x1FFF_FFFF
#: ASAM MDF 4 header time flag: ``abs_time`` is local wall-clock time, not UTC
_LOCAL_TIME_FLAG = 1
#: ASAM MDF 4 source type "bus" and bus type "CAN"
_SOURCE_BUS = 2
_BUS_TYPE_CAN = 2


@dataclass(frozen=True)
class MdfFrames:
    """The CAN frames of an MDF file in time order, with the bus channel of each frame.

    Parameters
    ----------
    frames : bridge.frames.FrameBatch
        The frames, in time order.
    bus_channel : numpy.ndarray
        Bus channel of each frame, uint8 (0 where the file records none).
    start_ns : int
        The header's measurement start [ns since the epoch, UTC].
    """

    frames: FrameBatch
    bus_channel: np.ndarray  # uint8, per frame (0 where the file records none)
    start_ns: int  # the header's measurement start [ns since the epoch, UTC]

    def batches(self, batch_frames: int, channels: set[str] | None = None) -> Iterator[FrameBatch]:
        """The frames in batches.

        Parameters
        ----------
        batch_frames : int
            Frames per batch (the last may have fewer).
        channels : set of str, optional
            Only these bus channels, as text (default: all).

        Yields
        ------
        bridge.frames.FrameBatch
            The next batch of frames.
        """
        frames = self.frames
        if channels is not None:
            frames = frames.select(np.isin(self.bus_channel.astype(str), sorted(channels)))
        for start in range(0, len(frames), batch_frames):
            yield frames.slice(start, start + batch_frames)


def is_mdf(path: str | os.PathLike[str]) -> bool:
    """Whether ``path`` is named as an MDF file (``.mf4``, ``.mdf``).

    Parameters
    ----------
    path : path-like
        The file; only its suffix is looked at.

    Returns
    -------
    bool
        True if the suffix is one of :data:`MDF_SUFFIXES`, in any case.
    """
    return Path(path).suffix.lower() in MDF_SUFFIXES


def read_mdf_frames(path: str | os.PathLike[str]) -> MdfFrames:
    """Every CAN frame of an MDF file.

    Parameters
    ----------
    path : path-like
        The MDF 4 bus logging file.

    Returns
    -------
    MdfFrames
        Its frames in time order (stable across channel groups), with their bus channels.

    Raises
    ------
    model.errors.ParameterError
        If the file is not MDF or holds no CAN logging.
    """
    with open_mdf(path) as mdf:
        start_ns = _start_ns(mdf.header)
        parts = [
            _group_frames(mdf, index, name, kind, start_ns)
            for index, group in enumerate(mdf.groups)
            if _is_can_source(group.channel_group.acq_source)
            for name, kind in _FRAME_CHANNELS.items()
            if name in {channel.name for channel in group.channels} and group.channel_group.cycles_nr
        ]
    if not parts:
        raise ParameterError(f"{path}: holds no CAN bus logging (no CAN_DataFrame channel group)")
    frames = FrameBatch.concat([frames for frames, _ in parts])
    channels = np.concatenate([channel for _, channel in parts])
    order = np.argsort(frames.t_ns, kind="stable")
    return MdfFrames(frames.select(order), channels[order], start_ns)


def _start_ns(header: object) -> int:
    """The header's start time as integer ns since the epoch, UTC."""
    abs_time = int(header.abs_time)
    if not header.time_flags & _LOCAL_TIME_FLAG:
        return abs_time
    offset = header.start_time.astimezone().utcoffset()  # local wall clock -> UTC
    return abs_time - int(offset.total_seconds()) * 1_000_000_000


def _is_can_source(source: object) -> bool:
    return source is not None and bool(source.source_type & _SOURCE_BUS) and source.bus_type == _BUS_TYPE_CAN


def _group_frames(
    mdf: object, index: int, name: str, kind: str, start_ns: int
) -> tuple[FrameBatch, np.ndarray]:
    """One channel group's frames as columns, from the structure channel's arrays."""
    signal = mdf.get(name, index, raw=True)
    records = signal.samples
    fields = set(records.dtype.names or ())
    n = records.shape[0]

    def member(suffix: str, dtype: type, default: int = 0) -> np.ndarray:
        key = f"{name}.{suffix}"
        return records[key].astype(dtype) if key in fields else np.full(n, default, dtype)

    raw_id = member("ID", np.uint32)
    extended = member("IDE", bool) if f"{name}.IDE" in fields else (raw_id & _EXTENDED_FLAG) != 0
    dlc = member("DLC", np.uint8)
    data = np.zeros((n, MAX_CLASSIC_DLC), np.uint8)
    if kind != "remote" and f"{name}.DataBytes" in fields:
        data = _data_bytes(records[f"{name}.DataBytes"], n)
        length = member("DataLength", np.int16, -1)
        length = np.where(length < 0, dlc, length)
        short = np.flatnonzero(length < MAX_CLASSIC_DLC)  # bytes past DataLength are not the frame's
        if short.size:
            data[short] *= np.arange(MAX_CLASSIC_DLC)[None, :] < length[short, None]
    frames = FrameBatch(
        t_ns=start_ns + np.rint(np.asarray(signal.timestamps, np.float64) * 1e9).astype(np.int64),
        arbitration_id=raw_id & np.uint32(_ID_MASK),
        is_extended=extended,
        is_remote=np.full(n, kind == "remote"),
        is_error=np.full(n, kind == "error"),
        dlc=dlc,
        data=data,
    )
    return frames, member("BusChannel", np.uint8)


def _data_bytes(column: np.ndarray, n: int) -> np.ndarray:
    """(n, 8) bytes from a ``.DataBytes`` member: a fixed byte array, or variable-length byte strings."""
    if column.dtype != object and column.ndim == 2:
        out = np.zeros((n, MAX_CLASSIC_DLC), np.uint8)
        width = min(column.shape[1], MAX_CLASSIC_DLC)
        out[:, :width] = column[:, :width]
        return out
    padded = b"".join(bytes(value)[:MAX_CLASSIC_DLC].ljust(MAX_CLASSIC_DLC, b"\0") for value in column)
    return np.frombuffer(padded, np.uint8).reshape(n, MAX_CLASSIC_DLC).copy()
