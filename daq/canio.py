"""python-can file-format plug-ins for our MCAP recordings (suffix ``.mcap``).

With the ``can.io.message_writer`` / ``can.io.message_reader`` entry points (see ``docs/replay.md``),
``python -m can.logger -f run.mcap`` writes a recording our tools read, ``python -m can.player
run.mcap`` plays one of ours, and ``can.Logger``/``can.LogReader`` open ``.mcap`` files.

The topic is the bus channel of the frames (``-c vcan0`` gives ``/can/vcan0``). A site set-up
(``--site=NAME|FILE.toml`` on the ``can.logger`` command line, or the ``LGP30_SITE`` environment
variable) records the site, the calibration and the decoded DBC channels, so that ``lgp30 analyze``
of the file needs no ``--scenario``.
"""

from __future__ import annotations

import argparse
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
#: environment variable naming the site set-up (scenario name or TOML file) when ``site`` is not given
SITE_VARIABLE = "LGP30_SITE"
#: topic channel when the first frame names none
DEFAULT_CHANNEL = "can0"
#: largest payload of a ``can_msgs/msg/Frame`` [bytes]; longer (CAN FD) frames are counted, not written
MAX_DATA_BYTES = 8


class MCAPWriter(MessageWriter):
    """A :class:`can.Listener` that records the frames it receives to an MCAP file through :class:`Recorder`.

    Frames go to ``/can/<channel>`` (and ``/decoded/*`` when ``dbc`` or a site is given) in batches of
    :data:`BATCH_FRAMES` frames or :data:`BATCH_AGE_NS`; chunks are flushed about every second.
    :meth:`stop` writes what is left and the summary; call it (or use ``with``).

    Parameters
    ----------
    file : path-like or binary file object
        The MCAP file to write, a path or a binary file object open for writing.
    channel : str, optional
        Bus name recorded in the topic and ``frame_id`` (default: the first frame's channel,
        as the bus the logger opened sets it; ``can0`` if it has none).
    dbc : path-like, optional
        A DBC whose messages are also recorded decoded (default with a site: the package DBC).
    site : str, optional
        Site set-up, a scenario name or TOML file (default: ``$LGP30_SITE``); its site and
        calibration are recorded as metadata.
    append : bool, default False
        python-can's logger option; an MCAP file cannot be appended to, so True is refused.
    **kwargs
        Any other option python-can passes; each is refused with a :class:`~model.errors.ParameterError`.
    """

    def __init__(
        self,
        file: str | os.PathLike[str] | BinaryIO,
        *,
        channel: str | None = None,
        dbc: str | os.PathLike[str] | None = None,
        site: str | None = None,
        append: bool = False,
        **kwargs: Any,
    ) -> None:
        if append:
            raise ParameterError(f"append={append!r}: an MCAP recording cannot be appended to")
        if kwargs:
            raise ParameterError(
                f"MCAPWriter has no option {sorted(kwargs)[0]!r} (options: channel, dbc, site)"
            )
        site = site if site is not None else os.environ.get(SITE_VARIABLE) or None
        self._file = file
        self._channel = None if channel is None else str(channel)
        self._metadata, self._dbc = (None, dbc) if site is None else _site_setup(str(site), dbc)
        self._recorder: Recorder | None = None
        self._pending: list[can.Message] = []
        self._pending_since_ns = 0
        #: frames with more than 8 data bytes (CAN FD), which can_msgs/msg/Frame cannot hold
        self.frames_too_long = 0

    def on_message_received(self, msg: can.Message) -> None:
        """Gather one frame, handing the batch to the recorder when it is full or old enough.

        Parameters
        ----------
        msg : can.Message
            The received frame; one with more than 8 data bytes is counted in
            :attr:`frames_too_long`, not recorded.
        """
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
            self._open_recorder(DEFAULT_CHANNEL).close()

    def _write_pending(self) -> None:
        if self._pending:
            recorder = self._open_recorder(self._pending[0].channel)
            batch, self._pending = frames_from_messages(self._pending), []
            recorder.write_frames(batch)

    def _open_recorder(self, first_channel: object) -> Recorder:
        """The recorder, opened on the first write with the channel of the first frame."""
        if self._recorder is None:
            channel = self._channel or (
                DEFAULT_CHANNEL if first_channel in (None, "") else str(first_channel)
            )
            self._recorder = Recorder(
                self._file,
                can_channel=channel,
                dbc_path=self._dbc,
                metadata=self._metadata,
                clock=time.monotonic_ns,
            )
        return self._recorder


def _site_setup(
    site: str, dbc: str | os.PathLike[str] | None
) -> tuple[dict[str, dict[str, str]], str | os.PathLike[str]]:
    """The metadata records of the site set-up ``site`` (a scenario name or TOML file), and the DBC.

    Imported here, not at the top: ``can.logger`` loads this plug-in before it opens the bus.
    """
    from daq.cli._setup import calibration_for, recording_metadata, scenario_from_args, site_of
    from daq.cli._sinks import DBC_FILE

    scenario = scenario_from_args(argparse.Namespace(scenario=site, seed=None, distance=None))
    setup = site_of(scenario)
    return recording_metadata(calibration_for(setup, None), setup, scenario), DBC_FILE if dbc is None else dbc


class MCAPReader(MessageReader):
    """The raw frames of an MCAP file (ours or any with ``can_msgs/msg/Frame``) as ``can.Message``.

    ``timestamp`` is the log time [s], ``channel`` the topic. The file is streamed: reading starts
    afresh at each iteration, one batch of frames in memory.

    Parameters
    ----------
    file : path-like or binary file object
        The MCAP file, a path or a seekable binary file object.
    topics : list of str, optional
        The ``/can/*`` topics to read (default: all, merged in time order).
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
