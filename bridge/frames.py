"""Frames and bus counters as the bus side hands them on: columnar batches of raw CAN frames.

Shared by the bridge (decoding, counters, the rig) and the logger; time is integer nanoseconds.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

import can
import numpy as np

#: data bytes of a classic CAN frame
MAX_CLASSIC_DLC = 8


@dataclass(frozen=True)
class FrameBatch:
    """Raw CAN frames as columns: ``data`` is (n, 8) uint8, zero-padded past ``dlc``.

    Parameters
    ----------
    t_ns : numpy.ndarray
        Receive times [ns], int64.
    arbitration_id : numpy.ndarray
        Identifiers, uint32.
    is_extended : numpy.ndarray
        Whether each identifier is extended (29-bit), bool.
    is_remote : numpy.ndarray
        Whether each frame is a remote frame, bool.
    is_error : numpy.ndarray
        Whether each frame is an error frame, bool.
    dlc : numpy.ndarray
        Data length codes, uint8.
    data : numpy.ndarray
        Data bytes, uint8, shape (n, 8), zero-padded past ``dlc``.
    """

    t_ns: np.ndarray  # int64
    arbitration_id: np.ndarray  # uint32
    is_extended: np.ndarray  # bool
    is_remote: np.ndarray  # bool
    is_error: np.ndarray  # bool
    dlc: np.ndarray  # uint8
    data: np.ndarray  # uint8, shape (n, 8)

    def __len__(self) -> int:
        return int(self.t_ns.shape[0])

    def slice(self, start: int, stop: int) -> FrameBatch:
        """Frames ``start:stop``.

        Parameters
        ----------
        start : int
            First row.
        stop : int
            Row after the last.

        Returns
        -------
        FrameBatch
            Those frames (views of these columns).
        """
        return FrameBatch(**{f: getattr(self, f)[start:stop] for f in self.__dataclass_fields__})

    def select(self, rows: np.ndarray) -> FrameBatch:
        """The frames at ``rows`` (a boolean mask or an index array), in that order.

        Parameters
        ----------
        rows : numpy.ndarray
            A boolean mask or an index array.

        Returns
        -------
        FrameBatch
            Those frames (copies).
        """
        return FrameBatch(**{f: getattr(self, f)[rows] for f in self.__dataclass_fields__})

    @classmethod
    def concat(cls, batches: Sequence[FrameBatch]) -> FrameBatch:
        """One batch of the frames of ``batches``, in order.

        Parameters
        ----------
        batches : sequence of FrameBatch
            The batches, at least one.

        Returns
        -------
        FrameBatch
            The joined batch (the only one itself, if one is given).
        """
        if len(batches) == 1:
            return batches[0]
        return cls(**{f: np.concatenate([getattr(b, f) for b in batches]) for f in cls.__dataclass_fields__})

    @classmethod
    def empty(cls) -> FrameBatch:
        """A batch of no frames."""
        return cls(
            t_ns=np.zeros(0, np.int64),
            arbitration_id=np.zeros(0, np.uint32),
            is_extended=np.zeros(0, bool),
            is_remote=np.zeros(0, bool),
            is_error=np.zeros(0, bool),
            dlc=np.zeros(0, np.uint8),
            data=np.zeros((0, 8), np.uint8),
        )


@dataclass
class BusStatistics:
    """Counters of the receive and decode path; ``received == decoded + sum(rejected)``.

    Parameters
    ----------
    received : int
        Frames received.
    decoded : int
        Frames decoded.
    rejected : dict of str to int
        Frames rejected, per reason (``unknown_id``, ``wrong_dlc``, ``out_of_range``, ``malformed``,
        ``implausible_jump``).
    lost : dict of str to int
        Per message, frames certainly lost (counter residues).
    unresolved : dict of str to int
        Per message, rolling-counter gaps that may hide whole counter wraps (or a sender stall).
    error_frames : int
        Error frames received.
    queue_overflow : int
        Frames dropped because the receive queue was full.
    """

    received: int = 0
    decoded: int = 0
    rejected: dict[str, int] = field(
        default_factory=lambda: {
            "unknown_id": 0,
            "wrong_dlc": 0,
            "out_of_range": 0,
            "malformed": 0,
            "implausible_jump": 0,
        }
    )
    lost: dict[str, int] = field(default_factory=dict)  # per message, certainly lost (counter residues)
    #: per message, rolling-counter gaps that may hide whole counter wraps (or a sender stall)
    unresolved: dict[str, int] = field(default_factory=dict)
    error_frames: int = 0
    queue_overflow: int = 0

    @property
    def rejected_total(self) -> int:
        """Frames rejected, all reasons."""
        return sum(self.rejected.values())

    @property
    def lost_total(self) -> int:
        """Frames certainly lost, all messages."""
        return sum(self.lost.values())

    @property
    def unresolved_total(self) -> int:
        """Unresolved counter gaps, all messages."""
        return sum(self.unresolved.values())


#: one frame as :func:`frames_from_rows` takes it: timestamp [s], identifier, extended, remote, error,
#: DLC, and the data bytes (the first 8) read as one little-endian integer
FrameRow = tuple[float, int, bool, bool, bool, int, int]


def timestamps_ns(seconds: Sequence[float]) -> np.ndarray:
    """``round(t * 1e9)`` of each timestamp, as a frame's ``t_ns`` (``np.rint`` rounds half to even,
    as ``round`` does, so the same integers).

    Parameters
    ----------
    seconds : sequence of float
        Timestamps [s since 1970].

    Returns
    -------
    numpy.ndarray
        The times [ns since 1970], int64.
    """
    return np.rint(np.asarray(seconds, dtype=np.float64) * 1e9).astype(np.int64)


def frames_from_rows(rows: Sequence[FrameRow]) -> FrameBatch:
    """Frames given as :data:`FrameRow` tuples as a :class:`FrameBatch`; ``t_ns = round(timestamp * 1e9)``.

    Parameters
    ----------
    rows : sequence of FrameRow
        The frames, in arrival order.

    Returns
    -------
    FrameBatch
        Their columns.
    """
    if not rows:
        return FrameBatch.empty()
    timestamp, arbitration_id, is_extended, is_remote, is_error, dlc, data = zip(*rows, strict=True)
    return FrameBatch(
        t_ns=timestamps_ns(timestamp),
        arbitration_id=np.array(arbitration_id, dtype=np.uint32),
        is_extended=np.array(is_extended, dtype=bool),
        is_remote=np.array(is_remote, dtype=bool),
        is_error=np.array(is_error, dtype=bool),
        dlc=np.array(dlc, dtype=np.uint8),
        # each little-endian 64-bit word, viewed as its bytes, is the zero-padded data of its frame
        data=np.array(data, dtype="<u8").view(np.uint8).reshape(len(rows), MAX_CLASSIC_DLC),
    )


def frames_from_messages(messages: Iterable[can.Message]) -> FrameBatch:
    """Received python-can messages as a :class:`FrameBatch`; ``t_ns = round(timestamp * 1e9)``.

    Data past 8 bytes (CAN FD) is cut, the DLC kept, so such frames are classified ``malformed``.

    Parameters
    ----------
    messages : iterable of can.Message
        The received messages, in arrival order.

    Returns
    -------
    FrameBatch
        Their columns.
    """
    return frames_from_rows([frame_row(m) for m in messages])


def frame_row(message: can.Message) -> FrameRow:
    """A python-can message as a :data:`FrameRow` (its data past 8 bytes cut, the DLC kept).

    Parameters
    ----------
    message : can.Message
        The message.

    Returns
    -------
    FrameRow
        Its row.
    """
    return (
        message.timestamp,
        message.arbitration_id,
        message.is_extended_id,
        message.is_remote_frame,
        message.is_error_frame,
        message.dlc,
        int.from_bytes(message.data[:MAX_CLASSIC_DLC], "little"),
    )
