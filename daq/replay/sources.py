"""Recorded frames as ``can.Message`` streams: our MCAP recordings, any ``can_msgs/msg/Frame`` MCAP,
ASAM MDF 4 bus logging (read as arrays, :mod:`daq.mdfio`) and python-can's log formats (ASC, BLF,
candump ``.log``, CSV, TRC ... through :class:`can.LogReader`).

A source is re-iterable (each ``iter()`` reads the file again from its start, for ``--loop``) and
streams the file: one batch of frames in memory per topic. After a pass that reached the end,
:attr:`lost` says what could not be read (empty when nothing was lost).
"""

from __future__ import annotations

import heapq
import itertools
import os
import pathlib
from collections.abc import Iterable, Iterator
from operator import attrgetter
from typing import BinaryIO, Protocol

import can
import can.io.player
import numpy as np

from daq.mcapio import ReadReport, RecordingError, RecordingReader
from daq.mcapio import records as rec
from daq.mdfio import is_mdf, read_mdf_frames
from daq.records import FrameBatch
from model.errors import ParameterError

#: frames decoded at a time per topic
BATCH_FRAMES = 4096


class FrameSource(Protocol):
    """What :func:`daq.replay.replay` plays: an iterable of ``can.Message`` that can say what was lost.

    A protocol: any object with ``name``, ``lost`` and ``__iter__`` is a source.

    Attributes
    ----------
    name : str
        The file played, for messages.
    lost : str
        What the last complete pass could not read (empty if nothing).
    """

    name: str
    lost: str

    def __iter__(self) -> Iterator[can.Message]: ...


class RecordingFrames:
    """Raw frames of an MCAP file's ``can_msgs/msg/Frame`` topics, merged in time order.

    Each message's ``channel`` is its topic (``/can/vcan0``); ``timestamp`` the log time [s].

    Parameters
    ----------
    source : path-like or binary file object
        The MCAP file, a path or a seekable binary file object (left open).
    topics : iterable of str, optional
        Topics to play (default: every ``/can/*`` topic); ParameterError names one not in the file.
    """

    def __init__(self, source: str | os.PathLike[str] | BinaryIO, topics: Iterable[str] | None = None):
        self._source = source
        self.name = os.fspath(source) if isinstance(source, (str, os.PathLike)) else str(source.name)
        self.lost = ""
        reader = RecordingReader(source)
        available = reader.channels
        self._close(reader)
        if not available:
            raise RecordingError(f"{self.name} holds no can_msgs/msg/Frame channel: no CAN frames to replay")
        wanted = list(dict.fromkeys(topics)) if topics is not None else available
        unknown = [topic for topic in wanted if topic not in available]
        if unknown:
            raise ParameterError(
                f"--topic {unknown[0]!r} is not a CAN topic of {self.name} (it has {', '.join(available)})"
            )
        #: the topics played, in the file's order
        self.topics: list[str] = wanted

    def __iter__(self) -> Iterator[can.Message]:
        readers = [RecordingReader(self._source) for _ in self.topics]
        try:
            streams = [
                _messages(_with_channel(reader.iter_frames(BATCH_FRAMES, topics=[topic]), topic))
                for reader, topic in zip(readers, self.topics, strict=True)
            ]
            yield from streams[0] if len(streams) == 1 else heapq.merge(*streams, key=attrgetter("timestamp"))
            self.lost = _describe_loss(readers[0].report)
        finally:
            for reader in readers:
                self._close(reader)

    def _close(self, reader: RecordingReader) -> None:
        if isinstance(self._source, (str, os.PathLike)):
            reader.close()


class MdfFrames:
    """Frames of an ASAM MDF 4 CAN bus logging file in time order; ``channel`` is the bus channel (text).

    Parameters
    ----------
    path : path-like
        The ``.mf4`` file (read whole at each iteration: about 24 bytes a frame).
    channels : iterable of str, optional
        Play only these bus channels (``"1"``, ``"2"`` ...; default: all).
    """

    def __init__(self, path: str | os.PathLike[str], channels: Iterable[str] | None = None):
        self.name = os.fspath(path)
        self.lost = ""
        self._channels = None if channels is None else set(channels)
        read_mdf_frames(path)  # a file that is not MDF, or holds no CAN logging, is refused here

    def __iter__(self) -> Iterator[can.Message]:
        read = read_mdf_frames(self.name)
        channel = read.bus_channel.astype(str)
        keep = (
            np.ones(len(channel), bool)
            if self._channels is None
            else np.isin(channel, sorted(self._channels))
        )
        frames, channel = read.frames.select(keep), channel[keep]
        for start in range(0, len(frames), BATCH_FRAMES):
            stop = start + BATCH_FRAMES
            yield from _messages([(frames.slice(start, stop), channel[start:stop].tolist())])


class LogFrames:
    """Frames of a python-can log file (the format from its suffix, ``.gz`` allowed).

    Parameters
    ----------
    path : path-like
        The log file.
    channels : iterable of str, optional
        Play only frames whose ``str(channel)`` is one of these (default: all).
    """

    def __init__(self, path: str | os.PathLike[str], channels: Iterable[str] | None = None):
        self.name = os.fspath(path)
        self.lost = ""
        self._channels = None if channels is None else set(channels)
        suffixes = pathlib.Path(path).suffixes
        suffix = suffixes[-2] if suffixes[-1:] == [".gz"] and len(suffixes) > 1 else "".join(suffixes[-1:])
        if suffix.lower() not in can.io.player.MESSAGE_READERS:
            known = ", ".join(sorted(can.io.player.MESSAGE_READERS))
            raise ParameterError(
                f"{self.name} is neither an MCAP recording nor a python-can log (suffix {suffix!r}; known: "
                f".mcap, {known})"
            )

    def __iter__(self) -> Iterator[can.Message]:
        self.lost = ""
        count = 0
        with can.LogReader(self.name) as reader:
            messages = iter(reader)
            while True:
                try:
                    message = next(messages)
                except StopIteration:
                    return
                except Exception as exc:  # foreign parsers raise anything (ValueError, struct.error, ...)
                    detail = " ".join(str(exc).split()) or type(exc).__name__
                    self.lost = f"{self.name} is unreadable after frame {count}: {detail}"
                    return
                count += 1
                if self._channels is None or str(message.channel) in self._channels:
                    yield message


def open_frames(path: str | os.PathLike[str], topics: Iterable[str] | None = None) -> FrameSource:
    """The frames of ``path``: MCAP if it starts with MCAP's magic, else MDF or a python-can log by suffix.

    Parameters
    ----------
    path : path-like
        The recording or log.
    topics : iterable of str, optional
        MCAP topics, or a log's channels (``str(message.channel)``), to play (default: all).

    Returns
    -------
    FrameSource
        A :class:`RecordingFrames`, :class:`MdfFrames` or :class:`LogFrames`.

    Raises
    ------
    FileNotFoundError, IsADirectoryError, PermissionError
        For a file that cannot be opened.
    RecordingError
        For an MCAP without CAN frames (or a ``.mcap`` that is not one).
    model.errors.ParameterError
        For an unknown format or topic.
    """
    with open(path, "rb") as file:
        head = file.read(len(rec.MAGIC))
    if head == rec.MAGIC or pathlib.Path(path).suffix.lower() == ".mcap":
        return RecordingFrames(path, topics)
    if is_mdf(path):
        return MdfFrames(path, topics)
    return LogFrames(path, topics)


def _with_channel(batches: Iterable[FrameBatch], channel: str) -> Iterator[tuple[FrameBatch, Iterable[str]]]:
    """Each batch with ``channel`` for each of its rows."""
    for batch in batches:
        yield batch, itertools.repeat(channel)


def _messages(batches: Iterable[tuple[FrameBatch, Iterable[str]]]) -> Iterator[can.Message]:
    """``can.Message`` per row of each (batch, channel per row); timestamp = t_ns / 1e9, correctly rounded."""
    for batch, channels in batches:
        raw = batch.data.tobytes()
        columns = zip(
            batch.t_ns.tolist(),
            batch.arbitration_id.tolist(),
            batch.is_extended.tolist(),
            batch.is_remote.tolist(),
            batch.is_error.tolist(),
            batch.dlc.tolist(),
            (raw[i : i + 8] for i in range(0, len(raw), 8)),
            channels,
            strict=False,
        )
        for t_ns, can_id, extended, remote, error, dlc, data, channel in columns:
            yield can.Message(
                timestamp=t_ns / 1_000_000_000,
                arbitration_id=can_id,
                is_extended_id=extended,
                is_remote_frame=remote,
                is_error_frame=error,
                dlc=dlc,
                data=b"" if remote else data[:dlc],
                channel=channel,
                check=False,
            )


def _describe_loss(report: ReadReport) -> str:
    """One line on what a pass over a damaged recording could not read; empty if it read all."""
    if report.complete:
        return ""
    last = "none" if report.last_good_t_ns is None else f"{report.last_good_t_ns / 1e9:.6f} s"
    return (
        f"damaged recording, replayed what was readable: {report.reason}; {report.chunks_damaged} chunks "
        f"damaged, {report.bytes_unreadable} bytes unreadable, last good frame at {last}"
    )
