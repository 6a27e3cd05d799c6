"""python-can file-format plug-ins for our MCAP recordings (suffix ``.mcap``).

With the ``can.io.message_writer`` / ``can.io.message_reader`` entry points (see ``docs/replay.md``),
``python -m can.logger -f run.mcap`` writes a recording our tools read, ``python -m can.player
run.mcap`` plays one of ours, and ``can.Logger``/``can.LogReader`` open ``.mcap`` files.
"""

from __future__ import annotations

import os
import time
from collections.abc import Iterator
from typing import Any, BinaryIO

import can
from can.io.generic import MessageReader, MessageWriter

from bridge.frames import frames_from_messages
from daq.mcapio import Recorder
from daq.replay.sources import RecordingFrames
from model.errors import ParameterError

#: frames gathered before they are handed to the recorder
BATCH_FRAMES = 1000
#: a gathered batch is also handed on once its first frame is this old by the wall clock [ns]
BATCH_AGE_NS = 100_000_000
#: largest payload of a ``can_msgs/msg/Frame`` [bytes]; longer (CAN FD) frames are counted, not written
MAX_DATA_BYTES = 8


class MCAPWriter(MessageWriter):
    """A :class:`can.Listener` that records the frames it receives to an MCAP file through :class:`Recorder`.

    Frames go to ``/can/<channel>`` (and ``/decoded/*`` when ``dbc`` is given) in batches of
    :data:`BATCH_FRAMES` frames or :data:`BATCH_AGE_NS`; chunks are flushed about every second.
    :meth:`stop` writes what is left and the summary; call it (or use ``with``).

    Parameters
    ----------
    file : path, or a binary file object open for writing
    channel : bus name recorded in the topic and ``frame_id``
    dbc : a DBC whose messages are also recorded decoded
    append : python-can's logger option; an MCAP file cannot be appended to, so True is refused
    """

    def __init__(
        self,
        file: str | os.PathLike[str] | BinaryIO,
        *,
        channel: str = "can0",
        dbc: str | os.PathLike[str] | None = None,
        append: bool = False,
        **kwargs: Any,
    ) -> None:
        if append:
            raise ParameterError(f"append={append!r}: an MCAP recording cannot be appended to")
        if kwargs:
            raise ParameterError(f"MCAPWriter has no option {sorted(kwargs)[0]!r} (options: channel, dbc)")
        self._recorder = Recorder(file, can_channel=str(channel), dbc_path=dbc, clock=time.monotonic_ns)
        self._pending: list[can.Message] = []
        self._pending_since_ns = 0
        #: frames with more than 8 data bytes (CAN FD), which can_msgs/msg/Frame cannot hold
        self.frames_too_long = 0

    def on_message_received(self, msg: can.Message) -> None:
        if len(msg.data) > MAX_DATA_BYTES or msg.dlc > MAX_DATA_BYTES:
            self.frames_too_long += 1
            return
        now = time.monotonic_ns()
        if not self._pending:
            self._pending_since_ns = now
        self._pending.append(msg)
        if len(self._pending) >= BATCH_FRAMES or now - self._pending_since_ns >= BATCH_AGE_NS:
            self._write_pending()

    def stop(self) -> None:
        """Write the frames gathered so far, the summary and the footer, and close the file."""
        try:
            self._write_pending()
        finally:
            self._recorder.close()

    def _write_pending(self) -> None:
        if self._pending:
            batch, self._pending = frames_from_messages(self._pending), []
            self._recorder.write_frames(batch)


class MCAPReader(MessageReader):
    """The raw frames of an MCAP file (ours or any with ``can_msgs/msg/Frame``) as ``can.Message``.

    ``timestamp`` is the log time [s], ``channel`` the topic. The file is streamed: reading starts
    afresh at each iteration, one batch of frames in memory.

    Parameters
    ----------
    file : path, or a seekable binary file object
    topics : the ``/can/*`` topics to read (default: all, merged in time order)
    """

    def __init__(self, file: str | os.PathLike[str] | BinaryIO, *, topics: list[str] | None = None) -> None:
        self._frames = RecordingFrames(file, topics)

    def __iter__(self) -> Iterator[can.Message]:
        return iter(self._frames)

    @property
    def lost(self) -> str:
        """What the last complete pass could not read (empty if nothing)."""
        return self._frames.lost

    def stop(self) -> None:
        """Nothing to release: each iteration opens and closes the file itself."""
