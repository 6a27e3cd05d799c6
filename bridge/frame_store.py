"""Frames kept as columns until the logger takes them, packed then, all of a message at once.

Fast mode's hand-over (:class:`bridge.handover.HandOverBus`) keeps its frames here. A reading
sent by the :class:`~bridge.publisher.Publisher` is kept as its signal values; :meth:`FrameStore.take`
packs each message's frames with :meth:`~bridge.codec.MessageCodec.pack_columns`, the same words
:meth:`~bridge.codec.MessageCodec.pack_values` makes one by one. Frames that arrive whole (python-can
messages, frames packed by the sender) are kept as rows. Either way the frames come out in the
order they were sent, as the columns :func:`bridge.frames.frames_from_rows` builds.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from bridge.codec import MessageCodec
from bridge.errors import EncodeError
from bridge.frames import MAX_CLASSIC_DLC, FrameBatch, FrameRow, frames_from_rows, timestamps_ns


class _Readings:
    """The frames of one message kept as readings: where each goes, its timestamp, values and Counter."""

    def __init__(self, codec: MessageCodec, counter_at: int) -> None:
        self.codec = codec
        self.counter_at = counter_at
        #: values per reading: every signal but Counter
        self.width = len(codec.signals) - 1
        self.places: list[int] = []
        self.timestamps: list[float] = []
        #: the readings' values, one after the other
        self.values: list[Any] = []
        self.counters: list[int] = []
        #: whether every value is a Python float, int or bool (what numpy reads as pack_values does)
        self.plain = True

    def words(self) -> tuple[Any, int, EncodeError | None]:
        """Each frame's data word, the first frame that cannot be packed (-1 for none) and why."""
        codec = self.codec
        if codec.packs_columns and self.plain:
            try:
                values = np.array(self.values, dtype=np.float64).reshape(len(self.counters), self.width)
            except OverflowError:  # an int past a double's range: pack_values says which
                return self._words_one_by_one()
            words, refused = codec.pack_columns(np.insert(values, self.counter_at, self.counters, axis=1))
            if refused < 0:
                return words, -1, None
        return self._words_one_by_one()

    def _words_one_by_one(self) -> tuple[Any, int, EncodeError | None]:
        """As :meth:`words`, each frame through ``pack_values``: its exact error for the first refused."""
        words: list[int] = []
        width, n = self.width, len(self.counters)
        for i in range(n):
            row = self.values[i * width : (i + 1) * width]
            row.insert(self.counter_at, self.counters[i])
            try:
                words.append(self.codec.pack_values(row))
            except EncodeError as exc:
                return np.array(words + [0] * (n - i), dtype=np.uint64), i, exc
        return np.array(words, dtype=np.uint64), -1, None


class FrameStore:
    """The frames sent since the last :meth:`take`, in order.

    Attributes
    ----------
    count : int
        Frames kept.
    refused : EncodeError or None
        Why the last :meth:`take` stopped before a frame (its values cannot be encoded); None if it
        did not. The frames from that one on are dropped.
    """

    def __init__(self) -> None:
        self.count = 0
        self.refused: EncodeError | None = None
        self._readings: dict[str, _Readings] = {}
        self._rows: list[FrameRow] = []
        self._row_places: list[int] = []

    def add_reading(
        self, codec: MessageCodec, counter_at: int, values: tuple[Any, ...], counter: int, timestamp: float
    ) -> None:
        """Keep a frame of ``codec`` by its values, to be packed at :meth:`take`.

        Parameters
        ----------
        codec : MessageCodec
            Its message (a classic 11-bit data frame).
        counter_at : int
            Where its ``Counter`` signal lies among the signals.
        values : tuple
            A physical value for every signal but ``Counter``, in signal order [DBC units].
        counter : int
            The ``Counter`` value.
        timestamp : float
            The frame's timestamp [s since 1970].

        Raises
        ------
        EncodeError
            For a number of values other than the message's signals but ``Counter``.
        """
        readings = self._readings.get(codec.name)
        if readings is None:
            readings = self._readings[codec.name] = _Readings(codec, counter_at)
        if len(values) != readings.width:
            raise EncodeError(f"{codec.name}: {len(values) + 1} values for {len(codec.signals)} signals")
        for value in values:
            kind = type(value)
            if kind is not float and kind is not int and kind is not bool:
                readings.plain = False
        readings.places.append(self.count)
        readings.timestamps.append(timestamp)
        readings.values.extend(values)
        readings.counters.append(counter)
        self.count += 1

    def add_row(self, row: FrameRow) -> None:
        """Keep a frame given whole.

        Parameters
        ----------
        row : FrameRow
            The frame.
        """
        self._row_places.append(self.count)
        self._rows.append(row)
        self.count += 1

    def take(self) -> FrameBatch:
        """The frames kept, oldest first, up to the first that cannot be encoded (see :attr:`refused`).

        Returns
        -------
        FrameBatch
            Their columns (``t_ns = round(timestamp * 1e9)``).
        """
        n, readings, rows, row_places = self.count, self._readings, self._rows, self._row_places
        self.count, self._readings, self._rows, self._row_places = 0, {}, [], []
        self.refused = None
        if not readings:
            return frames_from_rows(rows)
        t_ns = np.empty(n, dtype=np.int64)
        arbitration_id = np.empty(n, dtype=np.uint32)
        dlc = np.empty(n, dtype=np.uint8)
        words = np.empty(n, dtype="<u8")
        flags = np.zeros((3, n), dtype=bool)  # extended, remote, error
        end = n
        for group in readings.values():
            places = np.array(group.places, dtype=np.intp)
            group_words, refused, error = group.words()
            if refused >= 0 and group.places[refused] < end:
                end, self.refused = group.places[refused], error
            t_ns[places] = timestamps_ns(group.timestamps)
            arbitration_id[places] = group.codec.frame_id
            dlc[places] = group.codec.length
            words[places] = group_words
        if rows:
            places = np.array(row_places, dtype=np.intp)
            whole = frames_from_rows(rows)
            t_ns[places] = whole.t_ns
            arbitration_id[places] = whole.arbitration_id
            dlc[places] = whole.dlc
            words[places] = whole.data.view("<u8").ravel()
            flags[:, places] = (whole.is_extended, whole.is_remote, whole.is_error)
        return FrameBatch(
            t_ns=t_ns[:end],
            arbitration_id=arbitration_id[:end],
            is_extended=flags[0, :end],
            is_remote=flags[1, :end],
            is_error=flags[2, :end],
            dlc=dlc[:end],
            data=words[:end].view(np.uint8).reshape(end, MAX_CLASSIC_DLC),
        )
