"""Fast encoding of DBC messages: one precompiled packer per message, bit-for-bit equal to cantools.

Each signal of a little-endian (``@1``) message is an unsigned field of ``length`` bits at bit
``start`` of the frame read as one little-endian integer. Encoding a physical value ``x`` is

    raw = round((x - offset) / scale),    word |= (raw mod 2**length) << start

(``round`` as Python rounds, like cantools), and the frame is ``word.to_bytes(dlc, "little")``.
Ranges are checked on the raw grid: ``raw`` must lie in ``[raw_min, raw_max]``, the grid points
inside the DBC's physical ``[min, max]``.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from cantools.database.can import Database, Message, Signal

from bridge.dbc import load_database, signal_range
from bridge.errors import DbcError, EncodeError

#: relative tolerance on the raw grid when turning a DBC range into raw limits (as cantools)
_GRID_TOLERANCE = 1e-6
#: longest field the vectorised decoder holds in an int64
_MAX_SIGNAL_BITS = 63
#: longest field :meth:`MessageCodec.pack_columns` packs (its raw values exact in a float64)
_MAX_COLUMN_BITS = 53


@dataclass(frozen=True)
class SignalLayout:
    """Where a signal sits in the frame and how raw maps to physical: ``x = raw * scale + offset``.

    Parameters
    ----------
    name : str
        The DBC signal name.
    start : int
        First bit of the field in the frame read as one little-endian integer.
    length : int
        Field width [bit], at most 63.
    signed : bool
        Whether the raw value is two's complement.
    scale : float
        Scale of the raw value, > 0 [DBC unit per raw step].
    offset : float
        Offset of the physical value [DBC unit].
    minimum : float
        The DBC's physical minimum [DBC unit].
    maximum : float
        The DBC's physical maximum [DBC unit].
    raw_min : int
        Lowest raw grid point inside ``[minimum, maximum]``.
    raw_max : int
        Highest raw grid point inside ``[minimum, maximum]``.
    """

    name: str
    start: int
    length: int
    signed: bool
    scale: float
    offset: float
    minimum: float
    maximum: float
    raw_min: int
    raw_max: int

    @classmethod
    def from_signal(cls, message: Message, signal: Signal) -> SignalLayout:
        """Layout of a cantools signal; DbcError for what this codec does not handle.

        Parameters
        ----------
        message : cantools.database.can.Message
            The message holding the signal.
        signal : cantools.database.can.Signal
            The signal.

        Returns
        -------
        SignalLayout
            Its layout, with the raw limits of its DBC range.

        Raises
        ------
        DbcError
            For a big-endian, float or multiplexed signal, one longer than 63 bits, a scale not
            > 0, a range that does not fit the field, or bits past the message's DLC.
        """
        where = f"{message.name}.{signal.name}"
        if signal.byte_order != "little_endian" or signal.is_float or signal.multiplexer_ids:
            raise DbcError(f"signal {where}: only little-endian (@1) integer signals are supported")
        if signal.length > _MAX_SIGNAL_BITS:
            raise DbcError(f"signal {where}: length={signal.length} bits exceeds {_MAX_SIGNAL_BITS}")
        minimum, maximum = signal_range(signal)
        scale, offset = float(signal.conversion.scale), float(signal.conversion.offset)
        if scale <= 0:
            raise DbcError(f"signal {where}: scale={scale} must be > 0")
        raw_min = math.ceil((minimum - offset) / scale - _GRID_TOLERANCE)
        raw_max = math.floor((maximum - offset) / scale + _GRID_TOLERANCE)
        half = 1 << (signal.length - 1)
        lo, hi = (-half, half - 1) if signal.is_signed else (0, 2 * half - 1)
        if raw_min > raw_max or raw_min < lo or raw_max > hi:
            raise DbcError(
                f"signal {where}: range [{minimum:g}, {maximum:g}] does not fit {signal.length} bits"
                f" ({'signed' if signal.is_signed else 'unsigned'}, scale {scale:g}, offset {offset:g})"
            )
        if signal.start + signal.length > 8 * message.length:
            raise DbcError(
                f"signal {where}: bits {signal.start}..{signal.start + signal.length - 1} "
                f"lie past DLC {message.length}"
            )
        return cls(
            name=signal.name,
            start=signal.start,
            length=signal.length,
            signed=signal.is_signed,
            scale=scale,
            offset=offset,
            minimum=minimum,
            maximum=maximum,
            raw_min=raw_min,
            raw_max=raw_max,
        )

    @property
    def mask(self) -> int:
        """``2**length - 1``."""
        return (1 << self.length) - 1

    @property
    def spans_field(self) -> bool:
        """Whether ``[raw_min, raw_max]`` holds every value of the field (no raw can be out of range)."""
        half = 1 << (self.length - 1)
        lo, hi = (-half, half - 1) if self.signed else (0, 2 * half - 1)
        return self.raw_min <= lo and self.raw_max >= hi


class MessageCodec:
    """Packer of one DBC message: physical values -> ``dlc`` bytes.

    Parameters
    ----------
    message : cantools.database.can.Message
        A classic 11-bit data frame message (not extended, FD or container).

    Attributes
    ----------
    name : str
        The message name.
    frame_id : int
        Its identifier.
    length : int
        Its DLC [byte].
    signals : tuple of SignalLayout
        Its signals' layouts.

    Raises
    ------
    DbcError
        For a message or a signal this codec does not handle.
    """

    def __init__(self, message: Message) -> None:
        if message.is_extended_frame or message.is_fd or message.is_container:
            raise DbcError(f"message {message.name}: only classic 11-bit data frames are supported")
        self.name: str = message.name
        self.frame_id: int = message.frame_id
        self.length: int = message.length
        self.signals: tuple[SignalLayout, ...] = tuple(
            SignalLayout.from_signal(message, s) for s in message.signals
        )
        self._signal_names = tuple(s.name for s in self.signals)
        self._masks = [s.mask for s in self.signals]
        #: whether :meth:`pack_columns` packs this message (every raw value exact in a float64)
        self.packs_columns: bool = all(s.length <= _MAX_COLUMN_BITS for s in self.signals)

    def encode(self, values: Mapping[str, float | int]) -> bytes:
        """The frame's data bytes for ``values`` (every signal, physical units); EncodeError if not.

        Parameters
        ----------
        values : mapping of str to float or int
            A physical value for every signal of the message, and nothing else [DBC units].

        Returns
        -------
        bytes
            The data bytes, ``length`` of them.

        Raises
        ------
        EncodeError
            For a missing or unknown signal, a value that is not a finite number, or one outside
            the DBC range.
        """
        return self.pack(values).to_bytes(self.length, "little")

    def pack(self, values: Mapping[str, Any]) -> int:
        """The frame's data for ``values`` as one little-endian integer (:meth:`encode` without the bytes).

        Parameters
        ----------
        values : mapping of str to float or int
            A physical value for every signal of the message, and nothing else [DBC units].

        Returns
        -------
        int
            The data bytes read as one little-endian integer, below ``2**(8 * length)``.

        Raises
        ------
        EncodeError
            For a missing or unknown signal, a value that is not a finite number, or one outside
            the DBC range.
        """
        try:
            ordered = [values[name] for name in self._signal_names]
        except KeyError as missing:
            raise EncodeError(f"{self.name}: signal {missing.args[0]!r} is missing from the values") from None
        word = self.pack_values(ordered)
        if len(values) != len(ordered):
            unknown = sorted(set(values) - set(self._signal_names))
            known = sorted(self._signal_names)
            raise EncodeError(f"{self.name}: unknown signal(s) {unknown} (known: {known})")
        return word

    def pack_values(self, values: Sequence[Any]) -> int:
        """The frame's data for ``values`` given in signal order, as one little-endian integer.

        Parameters
        ----------
        values : sequence of float or int
            A physical value for every signal of the message, in the order of :attr:`signals`
            [DBC units].

        Returns
        -------
        int
            The data bytes read as one little-endian integer, below ``2**(8 * length)``.

        Raises
        ------
        EncodeError
            For a number of values other than the signals', a value that is not a finite number,
            or one outside the DBC range.
        """
        # the values are typed Any because they are checked here: compiled (daq.native), a typed
        # parameter would turn a value that is not a number into a TypeError instead
        signals, masks = self.signals, self._masks
        if len(values) != len(signals):
            raise EncodeError(f"{self.name}: {len(values)} values for {len(signals)} signals")
        word = 0
        for i in range(len(signals)):
            value, s = values[i], signals[i]
            try:
                if type(value) is float:  # the instruments' readings: float arithmetic, unboxed when compiled
                    number: float = value
                    raw = round((number - s.offset) / s.scale)
                else:  # int, bool, numpy scalars (anything else is a TypeError here)
                    raw = round((value - s.offset) / s.scale)
            except (TypeError, ValueError, OverflowError):
                raise EncodeError(f"{self.name}.{s.name}: value {value!r} is not a finite number") from None
            if raw < s.raw_min or raw > s.raw_max:
                raise self._range_error(s.name, value)
            word |= (raw & masks[i]) << s.start
        return word

    def pack_columns(self, values: Any) -> tuple[Any, int]:
        """The data of many frames at once: row ``i`` as :meth:`pack_values` packs ``values[i]``.

        The same arithmetic on the same doubles (``np.rint`` rounds half to even, as ``round``), so
        the same words, for a message whose signals are at most 53 bits (:attr:`packs_columns`).

        Parameters
        ----------
        values : numpy.ndarray
            float64, shape (frames, signals): a physical value per signal in :attr:`signals` order
            [DBC units].

        Returns
        -------
        words : numpy.ndarray
            uint64 per frame: its data bytes read as one little-endian integer; 0 for a refused row.
        first_refused : int
            The first row :meth:`pack_values` refuses (a value not finite or outside the DBC range), or
            -1 for none.
        """
        packed = np.ones(values.shape[0], dtype=bool)
        words = np.zeros(values.shape[0], dtype=np.uint64)
        for i in range(len(self.signals)):
            s = self.signals[i]
            raw = np.rint((values[:, i] - s.offset) / s.scale)
            inside = (raw >= s.raw_min) & (raw <= s.raw_max)  # False for NaN
            packed &= inside
            field = np.where(inside, raw, 0.0).astype(np.int64) & self._masks[i]
            words |= field.astype(np.uint64) << np.uint64(s.start)
        refused = np.flatnonzero(~packed)
        words[refused] = 0
        return words, int(refused[0]) if refused.size else -1

    def _range_error(self, name: str, value: object) -> EncodeError:
        layout = next(s for s in self.signals if s.name == name)
        return EncodeError(
            f"{self.name}.{name}: value {value!r} is outside the DBC range "
            f"[{layout.minimum:g}, {layout.maximum:g}]"
        )


class Codec:
    """Packers for every message of a database (the package DBC by default), by name and by ID.

    Parameters
    ----------
    db : cantools.database.can.Database or None
        The DBC; None for the package's ``lgp30.dbc``.

    Attributes
    ----------
    messages : dict of str to MessageCodec
        The packers by message name.
    by_id : dict of int to MessageCodec
        The packers by frame identifier.
    """

    def __init__(self, db: Database | None = None) -> None:
        db = load_database() if db is None else db
        self.messages: dict[str, MessageCodec] = {m.name: MessageCodec(m) for m in db.messages}
        self.by_id: dict[int, MessageCodec] = {c.frame_id: c for c in self.messages.values()}

    def __getitem__(self, message_name: str) -> MessageCodec:
        try:
            return self.messages[message_name]
        except KeyError:
            raise EncodeError(
                f"message={message_name!r} is not in the DBC (known: {', '.join(self.messages)})"
            ) from None

    def encode(self, message_name: str, values: Mapping[str, float | int]) -> bytes:
        """The data bytes of ``message_name`` for ``values`` (physical units).

        Parameters
        ----------
        message_name : str
            The DBC message name.
        values : mapping of str to float or int
            A physical value for every signal of the message [DBC units].

        Returns
        -------
        bytes
            The data bytes.

        Raises
        ------
        EncodeError
            For an unknown message, or values :meth:`MessageCodec.encode` refuses.
        """
        return self[message_name].encode(values)


@functools.cache
def default_codec() -> Codec:
    """The codec of the package DBC, built once per process."""
    return Codec()


def encode(message_name: str, values: Mapping[str, float | int]) -> bytes:
    """Encode with the package DBC: ``values`` (every signal, physical units) -> data bytes.

    Parameters
    ----------
    message_name : str
        The DBC message name.
    values : mapping of str to float or int
        A physical value for every signal of the message [DBC units].

    Returns
    -------
    bytes
        The data bytes.

    Raises
    ------
    EncodeError
        For an unknown message, or values :meth:`MessageCodec.encode` refuses.
    """
    return default_codec().encode(message_name, values)
