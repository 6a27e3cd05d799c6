"""Sending DBC messages onto a bus: encoding, rolling counters, simulated timestamps and pacing.

In real-time mode a frame stamped ``t_ns`` (simulated time) leaves at the absolute deadline
``start + t_ns`` of a monotonic clock, ``start`` fixed by the first frame: the publisher sleeps
until about 1 ms before it and spins the rest, so errors never accumulate. In fast mode it never
waits. Either way the frame's timestamp is ``(epoch_ns + t_ns) / 1e9`` [s], with ``epoch_ns``
fixed when the publisher starts. In fast mode onto a :class:`~bridge.handover.HandOverBus` the
frames go straight into its store, without a ``can.Message`` each, a reading as its values (packed
with its message's others when the logger takes them: the same frames).
"""

from __future__ import annotations

import math
import re
import time
from collections.abc import Callable, Mapping
from operator import attrgetter

import can
from cantools.database.can import Database

from bridge.bus import bus_error
from bridge.codec import Codec, MessageCodec, default_codec
from bridge.counters import COUNTER_MODULUS, COUNTER_SIGNAL
from bridge.dbc import cycle_time_ns, load_database
from bridge.errors import EncodeError
from bridge.frame_store import FrameStore
from bridge.handover import HandOverBus
from bridge.pacing import interface_gone, wait_until
from model.errors import ParameterError


class Publisher:
    """Encode and send DBC messages with a per-message 4-bit rolling counter.

    Parameters
    ----------
    bus : can.BusABC
        An open python-can bus.
    realtime : bool
        Wait for each frame's deadline (True) or send as fast as possible (False).
    codec : Codec or None
        The message packers; None for the package DBC's.
    epoch_ns : int or None
        Wall-clock time [ns since 1970] of simulated ``t_ns = 0``; now when None.
    send_timeout_s : float or None
        How long ``bus.send`` may block on a full queue [s].
    clock_ns : callable
        Monotonic clock for the deadlines [ns].

    Attributes
    ----------
    start_monotonic_ns : int or None
        Monotonic time [ns] of simulated t = 0, fixed by the first send (so set-up time is not lost).
    frames_sent : int
        Frames handed to the bus without error.
    send_errors : int
        Frames the bus refused without failing (full queue, transmit buffer busy).
    error_frames_sent : int
        Error frames sent on request (fault injection).
    max_late_ns : int
        Worst lateness of a real-time send after its deadline [ns].
    """

    def __init__(
        self,
        bus: can.BusABC,
        realtime: bool,
        codec: Codec | None = None,
        epoch_ns: int | None = None,
        send_timeout_s: float | None = 0.001,
        clock_ns: Callable[[], int] = time.perf_counter_ns,
    ) -> None:
        self.bus = bus
        self.realtime = realtime
        self.codec = default_codec() if codec is None else codec
        self.epoch_ns = time.time_ns() if epoch_ns is None else int(epoch_ns)
        self.send_timeout_s = send_timeout_s
        self._clock_ns = clock_ns
        #: monotonic time [ns] of simulated t = 0, fixed by the first send (so set-up time is not lost)
        self.start_monotonic_ns: int | None = None
        #: frames handed to the bus without error
        self.frames_sent = 0
        #: frames the bus refused without failing (full queue, transmit buffer busy)
        self.send_errors = 0
        #: error frames sent on request (fault injection)
        self.error_frames_sent = 0
        #: worst lateness of a real-time send after its deadline [ns]
        self.max_late_ns = 0
        self._counters = dict.fromkeys(self.codec.messages, 0)
        self._counter_modulus = COUNTER_MODULUS  # read once: a module global costs a look-up a frame
        #: per message with a Counter: its packer, the getter of a reading's other signals, Counter's place
        self._reading_layouts = {
            name: _reading_layout(codec)
            for name, codec in self.codec.messages.items()
            if any(s.name == COUNTER_SIGNAL for s in codec.signals)
        }
        #: in fast mode, an in-process hand-over bus's store takes the frames straight in (no can.Message)
        self._store: FrameStore | None = bus.frames if isinstance(bus, HandOverBus) and not realtime else None

    def send(self, message_name: str, values: Mapping[str, float | int], t_ns: int) -> bool:
        """Send ``message_name`` with ``values`` (physical, without ``Counter``) stamped at ``t_ns``.

        Parameters
        ----------
        message_name : str
            The DBC message name.
        values : mapping of str to float or int
            A physical value for every signal but ``Counter`` [DBC units].
        t_ns : int
            Simulated time of the frame [ns].

        Returns
        -------
        bool
            True when sent, False when the bus refused it (counted in :attr:`send_errors`).

        Raises
        ------
        EncodeError
            For bad values, or a ``Counter`` among them.
        BusError
            When the interface has gone away.
        """
        codec = self.codec[message_name]
        if COUNTER_SIGNAL in values:
            raise EncodeError(f"{message_name}: {COUNTER_SIGNAL} is added by the publisher, not the caller")
        return self._send(codec, codec.pack({**values, COUNTER_SIGNAL: self._counters[message_name]}), t_ns)

    def send_reading(self, message_name: str, reading: object, t_ns: int) -> bool:
        """Send ``message_name`` with the signals read from the fields of ``reading``, stamped at ``t_ns``.

        The same frame as :meth:`send` with the values by signal name, without building them: the
        fields are read in DBC signal order (worked out once per message).

        Parameters
        ----------
        message_name : str
            The DBC message name.
        reading : object
            Its signals but ``Counter`` as attributes, in snake_case (``BridgeCounts`` as
            ``bridge_counts``) [DBC units].
        t_ns : int
            Simulated time of the frame [ns].

        Returns
        -------
        bool
            True when sent, False when the bus refused it (counted in :attr:`send_errors`).

        Raises
        ------
        EncodeError
            For a message not in the DBC or without ``Counter``, or bad values (onto a hand-over
            bus in fast mode, bad values are found when the frames are taken: ``HandOverBus.refused``).
        BusError
            When the interface has gone away.
        """
        try:
            codec, fields, counter_at = self._reading_layouts[message_name]
        except KeyError:
            raise EncodeError(
                f"message={message_name!r} is not a DBC message with a {COUNTER_SIGNAL} "
                f"(known: {', '.join(self._reading_layouts)})"
            ) from None
        if self._store is not None:
            counter = self._advance_counter(message_name)
            self._store.add_reading(codec, counter_at, fields(reading), counter, self._timestamp(t_ns))
            self.frames_sent += 1
            return True
        values = list(fields(reading))
        values.insert(counter_at, self._counters[message_name])
        return self._send(codec, codec.pack_values(values), t_ns)

    def _send(self, codec: MessageCodec, data: int, t_ns: int) -> bool:
        """Send the frame of ``codec`` with ``data`` (its Counter in it) and advance the counter."""
        # the counter advances even when the bus refuses the frame, so the receiver sees the gap
        self._advance_counter(codec.name)
        timestamp = self._timestamp(t_ns)
        if self._store is not None:
            self._store.add_row((timestamp, codec.frame_id, False, False, False, codec.length, data))
            self.frames_sent += 1
            return True
        message = can.Message(
            timestamp=timestamp,
            arbitration_id=codec.frame_id,
            is_extended_id=False,
            dlc=codec.length,
            data=data.to_bytes(codec.length, "little"),
            check=False,
        )
        if self.realtime:
            if self.start_monotonic_ns is None:
                self.start_monotonic_ns = self._clock_ns() - t_ns
            self._wait_until(self.start_monotonic_ns + t_ns)
        try:
            self.bus.send(message, timeout=self.send_timeout_s)
        except can.CanOperationError as exc:
            if interface_gone(exc):
                raise bus_error(exc, type(self.bus).__name__, self.bus.channel_info, "send on") from exc
            self.send_errors += 1
            return False
        self.frames_sent += 1
        return True

    def _advance_counter(self, message_name: str) -> int:
        """The Counter of ``message_name``'s next frame; the one after it is kept for the frame after."""
        counter = self._counters[message_name]
        self._counters[message_name] = (counter + 1) % self._counter_modulus
        return counter

    def _timestamp(self, t_ns: int) -> float:
        """The timestamp [s since 1970] of a frame stamped ``t_ns`` (simulated time [ns])."""
        return (self.epoch_ns + t_ns) / 1e9

    def send_error_frame(self, t_ns: int) -> bool:
        """Send a CAN error frame stamped at ``t_ns`` (fault injection), counted in ``error_frames_sent``.

        Parameters
        ----------
        t_ns : int
            Simulated time of the frame [ns].

        Returns
        -------
        bool
            True when sent, False when the bus refused it (counted in :attr:`send_errors`).
        """
        message = can.Message(
            timestamp=self._timestamp(t_ns),
            is_error_frame=True,
            arbitration_id=0,
            dlc=8,
            data=bytes(8),
        )
        try:
            self.bus.send(message, timeout=self.send_timeout_s)
        except can.CanOperationError:
            self.send_errors += 1
            return False
        self.error_frames_sent += 1
        return True

    def _wait_until(self, deadline_ns: int) -> None:
        late = wait_until(deadline_ns, self._clock_ns)
        self.max_late_ns = max(self.max_late_ns, late or 0)


def _reading_layout(codec: MessageCodec) -> tuple[MessageCodec, Callable[[object], tuple], int]:
    """``codec``, the getter of a reading's signals but Counter (a tuple in DBC order), Counter's place."""
    names = [s.name for s in codec.signals]
    fields = [re.sub(r"(?<!^)(?=[A-Z])", "_", name).lower() for name in names if name != COUNTER_SIGNAL]
    getter: Callable[[object], tuple]
    if len(fields) > 1:
        getter = attrgetter(*fields)
    else:  # attrgetter gives a bare value, not a tuple, for one name

        def getter(reading: object) -> tuple:
            return tuple(getattr(reading, field) for field in fields)

    return codec, getter, names.index(COUNTER_SIGNAL)


class Schedule:
    """Which messages are due at a physics tick: those whose cycle time divides ``t_ns``.

    Parameters
    ----------
    cycle_ns : mapping of str to int
        Cycle time [ns] per message name, in sending order.
    step_ns : int
        The physics step [ns]; every cycle must be a multiple of it so no message is skipped.

    Attributes
    ----------
    cycle_ns : dict of str to int
        As given (read once: the messages due per tick are worked out from it as ticks come).
    step_ns : int
        As given.

    Raises
    ------
    model.errors.ParameterError
        If ``step_ns`` is not > 0 or a cycle is not a positive multiple of it.
    """

    def __init__(self, cycle_ns: Mapping[str, int], step_ns: int) -> None:
        if step_ns <= 0:
            raise ParameterError(f"step_ns={step_ns} must be > 0")
        for name, cycle in cycle_ns.items():
            if cycle <= 0 or cycle % step_ns:
                raise ParameterError(
                    f"cycle time of {name} ({cycle} ns) is not a positive multiple of step_ns={step_ns}"
                )
        self.cycle_ns = dict(cycle_ns)
        self.step_ns = step_ns
        #: steps after which the messages due repeat (the cycles' least common multiple, in steps)
        self._period_steps = math.lcm(*(cycle // step_ns for cycle in self.cycle_ns.values()))
        #: the messages due per phase (step number modulo the period), filled as phases come
        self._due_by_phase: dict[int, tuple[str, ...]] = {}

    @classmethod
    def from_database(cls, step_ns: int, db: Database | None = None) -> Schedule:
        """The schedule of every message of ``db`` (the package DBC by default), in DBC order.

        Parameters
        ----------
        step_ns : int
            The physics step [ns].
        db : cantools.database.can.Database or None
            The DBC; None for the package's ``lgp30.dbc``.

        Returns
        -------
        Schedule
            The schedule.
        """
        db = load_database() if db is None else db
        return cls({m.name: cycle_time_ns(m) for m in db.messages}, step_ns)

    def due(self, t_ns: int) -> tuple[str, ...]:
        """Names of the messages due at tick ``t_ns`` (a multiple of ``step_ns``), in schedule order.

        Parameters
        ----------
        t_ns : int
            The tick [ns], a multiple of ``step_ns``.

        Returns
        -------
        tuple of str
            The message names.

        Raises
        ------
        model.errors.ParameterError
            If ``t_ns`` is not a multiple of ``step_ns``.
        """
        step_ns = self.step_ns
        if t_ns % step_ns:  # % and // rather than divmod, which mypyc calls through Python
            raise ParameterError(f"t_ns={t_ns} is not a multiple of step_ns={step_ns}")
        phase = t_ns // step_ns % self._period_steps
        names = self._due_by_phase.get(phase)
        if names is None:
            names = tuple(name for name, cycle in self.cycle_ns.items() if t_ns % cycle == 0)
            self._due_by_phase[phase] = names
        return names
