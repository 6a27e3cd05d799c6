"""Vectorised decoding of a :class:`daq.records.FrameBatch` with the DBC: no Python loop per frame.

Each frame's 8 data bytes are read as one little-endian uint64 word; for a signal at bit ``start``
of ``length`` bits, ``raw = (word >> start) & (2**length - 1)``, sign-extended for signed signals as
``(raw ^ s) - s`` with ``s = 2**(length - 1)``, and ``x = raw * scale + offset`` [DBC units].

Every frame ends in exactly one place, so ``received == decoded + sum(rejected)``:

- ``malformed``: remote frames, error frames, extended (29-bit) identifiers, DLC > 8;
- ``unknown_id``: an 11-bit data frame whose ID the DBC does not define;
- ``wrong_dlc``: DLC differs from the DBC's message length;
- ``out_of_range``: a signal's raw value lies outside the grid points of the DBC's ``[min, max]``;
- ``implausible_jump``: not set here but by :class:`bridge.counters.JumpFilter`, which needs the
  frames before (a cumulative pulse count that moved faster than the instrument can count);
- decoded: everything else.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from cantools.database.can import Database

from bridge.codec import MessageCodec
from bridge.dbc import load_database
from bridge.frames import MAX_CLASSIC_DLC, BusStatistics, FrameBatch

#: rejection reasons, in the order frames are classified
REJECT_REASONS = ("malformed", "unknown_id", "wrong_dlc", "out_of_range", "implausible_jump")
#: per-frame status code of each rejection reason (0 = decoded)
STATUS = {reason: code for code, reason in enumerate(REJECT_REASONS, start=1)}


@dataclass(frozen=True)
class DecodedMessage:
    """The decoded frames of one message: ``rows`` index the batch, ``signals`` are physical, float64.

    Parameters
    ----------
    name : str
        The DBC message name.
    rows : numpy.ndarray
        Row of each frame in the batch, int64, ascending (arrival order).
    t_ns : numpy.ndarray
        Receive time of each frame [ns], int64.
    signals : dict of str to numpy.ndarray
        Physical values per DBC signal name [DBC units], float64.
    """

    name: str
    rows: np.ndarray  # int64, ascending (arrival order)
    t_ns: np.ndarray  # int64
    signals: dict[str, np.ndarray]  # float64 per DBC signal name

    def __len__(self) -> int:
        return int(self.rows.shape[0])

    def rows_in(self, start: int, stop: int) -> DecodedMessage:
        """The frames of batch rows ``start:stop``, their ``rows`` counted from ``start``.

        Parameters
        ----------
        start : int
            First batch row.
        stop : int
            Batch row after the last.

        Returns
        -------
        DecodedMessage
            Those frames (views of these arrays).
        """
        lo, hi = (int(i) for i in np.searchsorted(self.rows, (start, stop)))
        return DecodedMessage(
            name=self.name,
            rows=self.rows[lo:hi] - start,
            t_ns=self.t_ns[lo:hi],
            signals={name: values[lo:hi] for name, values in self.signals.items()},
        )

    @staticmethod
    def concat(parts: Sequence[tuple[DecodedMessage, int]]) -> DecodedMessage:
        """One message from those of consecutive batches, each given with its batch's first row.

        Parameters
        ----------
        parts : sequence of (DecodedMessage, int)
            Each batch's message with the row of the joined batch its first frame lands on; not empty.

        Returns
        -------
        DecodedMessage
            The joined message, its ``rows`` counted in the joined batch.
        """
        first = parts[0][0]
        return DecodedMessage(
            name=first.name,
            rows=np.concatenate([m.rows + offset for m, offset in parts]),
            t_ns=np.concatenate([m.t_ns for m, _ in parts]),
            signals={name: np.concatenate([m.signals[name] for m, _ in parts]) for name in first.signals},
        )


@dataclass(frozen=True)
class DecodedBatch:
    """Result of :meth:`BatchDecoder.decode`: every known message (possibly empty) and the counts.

    Parameters
    ----------
    messages : dict of str to DecodedMessage
        Every message of the DBC by name, possibly without frames.
    received : int
        Frames in the batch.
    rejected : dict of str to int
        Frames rejected, per reason of :data:`REJECT_REASONS`.
    error_frames : int
        Error frames in the batch (also counted as malformed).
    status : numpy.ndarray
        Per frame of the batch: 0 decoded, else 1 + the index of its reason in REJECT_REASONS.
    """

    messages: dict[str, DecodedMessage]
    received: int
    rejected: dict[str, int]
    error_frames: int
    #: per frame of the batch: 0 decoded, else 1 + the index of its reason in REJECT_REASONS
    status: np.ndarray

    @property
    def decoded(self) -> int:
        """Frames decoded into :attr:`messages`."""
        return sum(len(m) for m in self.messages.values())

    def add_to(self, stats: BusStatistics) -> None:
        """Accumulate this batch's counts into ``stats`` (received, decoded, rejected, error frames).

        Parameters
        ----------
        stats : BusStatistics
            The running counts, changed in place.
        """
        stats.received += self.received
        stats.decoded += self.decoded
        stats.error_frames += self.error_frames
        for reason, count in self.rejected.items():
            stats.rejected[reason] = stats.rejected.get(reason, 0) + count


class BatchDecoder:
    """Decode whole :class:`FrameBatch` columns with the messages of ``db`` (the package DBC by default).

    Parameters
    ----------
    db : cantools.database.can.Database or None
        The DBC; None for the package's ``lgp30.dbc``.
    """

    def __init__(self, db: Database | None = None) -> None:
        db = load_database() if db is None else db
        self._codecs = tuple(sorted((MessageCodec(m) for m in db.messages), key=lambda c: c.frame_id))
        self._ids = np.array([c.frame_id for c in self._codecs], dtype=np.uint32)
        self._none = tuple(_no_frames(c) for c in self._codecs)

    def decode(self, frames: FrameBatch) -> DecodedBatch:
        """Classify and decode every frame of ``frames``.

        Parameters
        ----------
        frames : FrameBatch
            The frames, in arrival order.

        Returns
        -------
        DecodedBatch
            The decoded messages, each frame's status and the counts per reason.
        """
        n = len(frames)
        dlc = frames.dlc.astype(np.int64)
        malformed = frames.is_remote | frames.is_error | frames.is_extended | (dlc > MAX_CLASSIC_DLC)
        slot = np.searchsorted(self._ids, frames.arbitration_id)
        slot_clipped = np.minimum(slot, len(self._ids) - 1)
        known = ~malformed & (self._ids[slot_clipped] == frames.arbitration_id)
        words = np.ascontiguousarray(frames.data, dtype=np.uint8).view("<u8").reshape(n)

        status = np.where(malformed, STATUS["malformed"], np.where(known, 0, STATUS["unknown_id"])).astype(
            np.uint8
        )
        rejected = {reason: 0 for reason in REJECT_REASONS}
        rejected["malformed"] = int(np.count_nonzero(malformed))
        rejected["unknown_id"] = int(n - rejected["malformed"] - np.count_nonzero(known))
        messages = {}
        for index, codec in enumerate(self._codecs):
            rows = np.flatnonzero(known & (slot_clipped == index))
            right_length = dlc[rows] == codec.length
            wrong = int(rows.shape[0] - np.count_nonzero(right_length))
            rejected["wrong_dlc"] += wrong
            if wrong:
                status[rows[~right_length]] = STATUS["wrong_dlc"]
                rows = rows[right_length]
            if rows.shape[0] == 0:  # common in small live batches: nothing to extract
                messages[codec.name] = self._none[index]
                continue
            word = words[rows]
            raws = {s.name: _extract(word, s.start, s.length, s.signed) for s in codec.signals}
            in_range = np.ones(rows.shape[0], dtype=bool)
            for s in codec.signals:
                if not s.spans_field:
                    in_range &= (raws[s.name] >= s.raw_min) & (raws[s.name] <= s.raw_max)
            out = int(rows.shape[0] - np.count_nonzero(in_range))
            rejected["out_of_range"] += out
            if out:
                status[rows[~in_range]] = STATUS["out_of_range"]
                rows = rows[in_range]
                raws = {name: raw[in_range] for name, raw in raws.items()}
            messages[codec.name] = DecodedMessage(
                name=codec.name,
                rows=rows,
                t_ns=frames.t_ns[rows],
                signals={s.name: _physical(raws[s.name], s.scale, s.offset) for s in codec.signals},
            )
        return DecodedBatch(
            messages=messages,
            received=n,
            rejected=rejected,
            error_frames=int(np.count_nonzero(frames.is_error)),
            status=status,
        )


def _no_frames(codec: MessageCodec) -> DecodedMessage:
    """The message with no frame in a batch (read-only empty arrays, shared by every such batch)."""
    empty_int, empty_float = np.zeros(0, np.int64), np.zeros(0, np.float64)
    empty_int.flags.writeable = empty_float.flags.writeable = False
    signals = {s.name: empty_float for s in codec.signals}
    return DecodedMessage(name=codec.name, rows=empty_int, t_ns=empty_int, signals=signals)


def _extract(word: np.ndarray, start: int, length: int, signed: bool) -> np.ndarray:
    """Raw integer field ``length`` bits at bit ``start`` of each uint64 word, as int64."""
    raw = ((word >> np.uint64(start)) & np.uint64((1 << length) - 1)).astype(np.int64)
    if signed:
        sign = np.int64(1 << (length - 1))
        raw = (raw ^ sign) - sign
    return raw


def _physical(raw: np.ndarray, scale: float, offset: float) -> np.ndarray:
    """``raw * scale + offset`` as float64 (the identity conversion is a plain cast, same values)."""
    if scale == 1.0 and offset == 0.0:
        return raw.astype(np.float64)
    return raw * scale + offset
