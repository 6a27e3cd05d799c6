"""Lost-frame counting from each message's 4-bit rolling counter, and implausible pulse-count jumps.

For consecutive frames of one message with counters ``c0, c1`` and times ``t0, t1`` [ns]:

    r      = (c1 - c0 - 1) mod 16                 frames certainly lost (the counter's residue)
    n_t    = round((t1 - t0) / cycle) - 1         frames missing, as far as the time gap can tell
    unresolved  where  n_t - r + 2 >= 16

``frames_lost`` counts ``r`` only: every one of those frames is certainly gone. A gap whose time
shows at least 14 cycles beyond the residue is *unresolved*: the 4-bit counter cannot tell 16 k
further lost frames from a sender that stalled and then sent on (frames stamped on arrival, as
SocketCAN does, or a slow emulated CPU), so such gaps are counted apart, never as loss.

:class:`JumpFilter` rejects frames whose cumulative ``PulseCount`` moved faster than the instrument
can count: more than the DBC's largest ``PulseRate`` allows over the time since the last accepted
frame plus one cycle (the cycle covers a late sender whose frames arrive bunched).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping

import numpy as np
from cantools.database.can import Database

from bridge.batch_decode import STATUS, DecodedBatch, DecodedMessage
from bridge.dbc import cycle_time_ns, load_database, signal_modulus
from model.errors import ParameterError

#: a gap is unresolved from ``modulus - WRAP_SLACK`` cycles beyond the residue on (arrival jitter of
#: up to 2 cycles does not make a resolved gap unresolved)
WRAP_SLACK = 2
#: name of the rolling-counter signal in every message
COUNTER_SIGNAL = "Counter"
#: modulus of the DBC's rolling ``Counter`` signals (their width: 4 bits, 16)
COUNTER_MODULUS = signal_modulus("TorqueBridge", COUNTER_SIGNAL)
#: cumulative pulse count and pulse rate signals of the counting instruments (radar, wheel pickup)
PULSE_COUNT_SIGNAL, PULSE_RATE_SIGNAL = "PulseCount", "PulseRate"


def _residue_and_cycles(
    t_ns: np.ndarray, counter: np.ndarray, cycle_ns: int, modulus: int
) -> tuple[np.ndarray, np.ndarray]:
    """Per gap: the counter's residue ``r`` and the frames missing by the time gap ``n_t``."""
    if cycle_ns <= 0:
        raise ParameterError(f"cycle_ns={cycle_ns} must be > 0")
    t = np.asarray(t_ns, dtype=np.int64)
    c = np.asarray(counter, dtype=np.int64)
    if t.shape != c.shape:
        raise ParameterError(f"t_ns and counter differ in shape: {t.shape} != {c.shape}")
    residue = np.mod(np.diff(c) - 1, modulus)
    from_time = (np.diff(t) + cycle_ns // 2) // cycle_ns - 1
    return residue, from_time


def lost_per_gap(
    t_ns: np.ndarray, counter: np.ndarray, cycle_ns: int, modulus: int = COUNTER_MODULUS
) -> np.ndarray:
    """Frames certainly lost in each gap between consecutive frames (length ``len(t_ns) - 1``), int64.

    r = (c1 - c0 - 1) mod 16 per gap: the counter's residue.

    Parameters
    ----------
    t_ns : numpy.ndarray
        Arrival times [ns], in arrival order.
    counter : numpy.ndarray
        Rolling counter values, same length.
    cycle_ns : int
        The message's cycle time [ns], > 0.
    modulus : int
        Counter modulus (16 for a 4-bit counter).

    Returns
    -------
    numpy.ndarray
        Frames certainly lost per gap, int64, ``len(t_ns) - 1`` of them.

    Raises
    ------
    model.errors.ParameterError
        If ``cycle_ns`` is not > 0 or the arrays differ in shape.
    """
    return _residue_and_cycles(t_ns, counter, cycle_ns, modulus)[0]


def unresolved_per_gap(
    t_ns: np.ndarray, counter: np.ndarray, cycle_ns: int, modulus: int = COUNTER_MODULUS
) -> np.ndarray:
    """Per gap (as :func:`lost_per_gap`): True where the time gap may hide whole counter wraps.

    A gap is unresolved where n_t - r + 2 >= modulus, n_t = round((t1 - t0) / cycle) - 1 the frames
    missing as far as the time gap can tell.

    Parameters
    ----------
    t_ns : numpy.ndarray
        Arrival times [ns], in arrival order.
    counter : numpy.ndarray
        Rolling counter values, same length.
    cycle_ns : int
        The message's cycle time [ns], > 0.
    modulus : int
        Counter modulus (16 for a 4-bit counter).

    Returns
    -------
    numpy.ndarray
        Bool per gap, ``len(t_ns) - 1`` of them.

    Raises
    ------
    model.errors.ParameterError
        If ``cycle_ns`` is not > 0 or the arrays differ in shape.
    """
    residue, from_time = _residue_and_cycles(t_ns, counter, cycle_ns, modulus)
    return from_time - residue + WRAP_SLACK >= modulus


class CounterTracker:
    """Running lost-frame totals per message, carrying the last (t_ns, counter) across batches.

    Parameters
    ----------
    cycle_ns : mapping of str to int
        Cycle time of each tracked message [ns].
    modulus : int
        Counter modulus (16 for a 4-bit counter).

    Attributes
    ----------
    cycle_ns : dict of str to int
        As given.
    modulus : int
        As given.
    lost : dict of str to int
        Frames certainly lost so far, per message.
    unresolved : dict of str to int
        Gaps the counter cannot resolve (loss of 16 k frames, or a sender stall), per message.
    """

    def __init__(self, cycle_ns: Mapping[str, int], modulus: int = COUNTER_MODULUS) -> None:
        self.cycle_ns = dict(cycle_ns)
        self.modulus = modulus
        #: frames certainly lost so far, per message
        self.lost: dict[str, int] = dict.fromkeys(self.cycle_ns, 0)
        #: gaps the counter cannot resolve (loss of 16 k frames, or a sender stall), per message
        self.unresolved: dict[str, int] = dict.fromkeys(self.cycle_ns, 0)
        self._last: dict[str, tuple[int, int]] = {}

    @classmethod
    def from_database(cls, db: Database | None = None) -> CounterTracker:
        """A tracker for every message of ``db`` (the package DBC by default) with its cycle time.

        Parameters
        ----------
        db : cantools.database.can.Database or None
            The DBC; None for the package's ``lgp30.dbc``.

        Returns
        -------
        CounterTracker
            The tracker, with the DBC's counter modulus.
        """
        db = load_database() if db is None else db
        return cls({m.name: cycle_time_ns(m) for m in db.messages})

    def update(self, message: str, t_ns: np.ndarray, counter: np.ndarray) -> int:
        """Count the frames lost in this batch of ``message`` (including the gap to the last batch).

        Parameters
        ----------
        message : str
            The message name, one of :attr:`cycle_ns`.
        t_ns : numpy.ndarray
            Arrival times of its frames [ns], in arrival order.
        counter : numpy.ndarray
            Their rolling counter values.

        Returns
        -------
        int
            Frames certainly lost (also added to :attr:`lost`).

        Raises
        ------
        model.errors.ParameterError
            For a message without a cycle time.
        """
        return int(self.gaps(message, t_ns, counter)[1].sum())

    def gaps(self, message: str, t_ns: np.ndarray, counter: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Like :meth:`update`, but per lossy or unresolved gap.

        Parameters
        ----------
        message : str
            The message name, one of :attr:`cycle_ns`.
        t_ns : numpy.ndarray
            Arrival times of its frames [ns], in arrival order.
        counter : numpy.ndarray
            Their rolling counter values.

        Returns
        -------
        t_ns : numpy.ndarray
            Time of the frame after each lossy or unresolved gap [ns], int64.
        lost : numpy.ndarray
            Frames certainly lost in it, int64.

        Raises
        ------
        model.errors.ParameterError
            For a message without a cycle time.
        """
        if message not in self.cycle_ns:
            raise ParameterError(f"message={message!r} has no cycle time (known: {', '.join(self.cycle_ns)})")
        t = np.asarray(t_ns, dtype=np.int64)
        c = np.asarray(counter, dtype=np.int64)
        if t.shape[0] == 0:
            return np.zeros(0, np.int64), np.zeros(0, np.int64)
        if message in self._last:
            t0, c0 = self._last[message]
            t, c = np.concatenate(([t0], t)), np.concatenate(([c0], c))
        lost = lost_per_gap(t, c, self.cycle_ns[message], self.modulus)
        unresolved = unresolved_per_gap(t, c, self.cycle_ns[message], self.modulus)
        self._last[message] = (int(t[-1]), int(c[-1]))
        self.lost[message] += int(lost.sum())
        self.unresolved[message] += int(np.count_nonzero(unresolved))
        lossy = (lost > 0) | unresolved
        return t[1:][lossy], lost[lossy]

    def update_decoded(self, batch: DecodedBatch) -> int:
        """Update from every message of a decoded batch that carries a ``Counter``; total lost.

        Parameters
        ----------
        batch : DecodedBatch
            The decoded frames.

        Returns
        -------
        int
            Frames certainly lost over the tracked messages.
        """
        return sum(
            self.update(name, decoded.t_ns, decoded.signals[COUNTER_SIGNAL])
            for name, decoded in batch.messages.items()
            if COUNTER_SIGNAL in decoded.signals and name in self.cycle_ns
        )


@dataclasses.dataclass(frozen=True)
class PulseLimit:
    """How fast one message's cumulative pulse count can move: at most ``max_rate_hz``.

    Parameters
    ----------
    max_rate_hz : float
        Largest pulse rate, the DBC maximum of ``PulseRate`` [Hz].
    cycle_ns : int
        The message's cycle time [ns].
    modulus : int
        Wrap of the ``PulseCount`` signal (2 ** its length).
    """

    max_rate_hz: float
    cycle_ns: int
    modulus: int


class JumpFilter:
    """Rejects frames whose cumulative pulse count jumped faster than the instrument can count.

    A frame is plausible after a reference frame when its count moved forward, modulo the signal's
    wrap, by at most ``max_rate_hz * (|dt| + cycle) + 1`` pulses (``dt`` [s] between the two frames;
    for a frame stamped earlier than the reference, a late one, the count must be that much lower).
    The reference is the last accepted frame, so one corrupt frame is rejected alone; a frame that is
    implausible after it but plausible after the rejected frame just before (the count restarted)
    is accepted and becomes the reference. State is carried across batches, so the result does not
    depend on how frames were batched.

    Parameters
    ----------
    limits : mapping of str to PulseLimit
        The limit of each filtered message.

    Attributes
    ----------
    limits : dict of str to PulseLimit
        As given.
    """

    def __init__(self, limits: Mapping[str, PulseLimit]) -> None:
        self.limits = dict(limits)
        self._reference: dict[str, tuple[int, int]] = {}
        self._rejected_last: dict[str, tuple[int, int]] = {}

    @classmethod
    def from_database(cls, db: Database | None = None) -> JumpFilter:
        """Limits for every message of ``db`` with PulseCount and PulseRate: the rate's DBC maximum.

        Parameters
        ----------
        db : cantools.database.can.Database or None
            The DBC; None for the package's ``lgp30.dbc``.

        Returns
        -------
        JumpFilter
            The filter.
        """
        db = load_database() if db is None else db
        limits = {}
        for message in db.messages:
            signals = {s.name: s for s in message.signals}
            if PULSE_COUNT_SIGNAL in signals and PULSE_RATE_SIGNAL in signals:
                limits[message.name] = PulseLimit(
                    max_rate_hz=float(signals[PULSE_RATE_SIGNAL].maximum),
                    cycle_ns=cycle_time_ns(message),
                    modulus=2 ** signals[PULSE_COUNT_SIGNAL].length,
                )
        return cls(limits)

    @staticmethod
    def _plausible(
        limit: PulseLimit, t0: np.ndarray, c0: np.ndarray, t1: np.ndarray, c1: np.ndarray
    ) -> np.ndarray:
        """Whether counts ``c1`` at ``t1`` can follow ``c0`` at ``t0`` (a late frame, ``t1 < t0``,
        must count correspondingly fewer pulses)."""
        dt = t1 - t0
        step = np.mod(np.where(dt >= 0, c1 - c0, c0 - c1), limit.modulus)
        return step <= limit.max_rate_hz * (np.abs(dt) + limit.cycle_ns) / 1e9 + 1

    def _accepted(self, name: str, t: np.ndarray, c: np.ndarray) -> np.ndarray:
        """Which frames of one message to keep (updates the carried state).

        Frame by frame, a frame is kept when it is plausible after the reference (the last kept frame),
        or after the frame rejected just before it. While no frame is pending rejection the reference
        is always the previous frame, so the run of frames that each follow their predecessor is kept
        at once (one vectorised check); only a frame that breaks the run is judged alone.
        """
        limit = self.limits[name]
        keep = np.zeros(t.size, bool)
        reference = self._reference.get(name, (int(t[0]), int(c[0])))
        rejected_last = self._rejected_last.pop(name, None)
        start = 0
        while start < t.size:
            if rejected_last is None:
                before_t = np.concatenate(([reference[0]], t[start:-1]))
                before_c = np.concatenate(([reference[1]], c[start:-1]))
                plausible = self._plausible(limit, before_t, before_c, t[start:], c[start:])
                run = plausible.size if plausible.all() else int(np.argmin(plausible))
                keep[start : start + run] = True
                if run:
                    reference = (int(t[start + run - 1]), int(c[start + run - 1]))
                start += run
                if start == t.size:
                    break
            one_t, one_c = t[start : start + 1], c[start : start + 1]
            if self._plausible(limit, *reference, one_t, one_c)[0] or (
                rejected_last is not None and self._plausible(limit, *rejected_last, one_t, one_c)[0]
            ):
                keep[start], reference, rejected_last = True, (int(one_t[0]), int(one_c[0])), None
            else:
                rejected_last = (int(one_t[0]), int(one_c[0]))
            start += 1
        self._reference[name] = reference
        if rejected_last is not None:
            self._rejected_last[name] = rejected_last
        return keep

    def apply(self, batch: DecodedBatch) -> DecodedBatch:
        """``batch`` less the implausible frames, counted under ``implausible_jump``.

        Parameters
        ----------
        batch : DecodedBatch
            The decoded frames.

        Returns
        -------
        DecodedBatch
            ``batch`` itself if every frame is plausible, else a copy without the implausible ones.
        """
        messages, status, rejected = dict(batch.messages), batch.status, dict(batch.rejected)
        for name in self.limits.keys() & messages.keys():
            message = messages[name]
            if not len(message):
                continue
            keep = self._accepted(name, message.t_ns, message.signals[PULSE_COUNT_SIGNAL].astype(np.int64))
            if keep.all():
                continue
            if status is batch.status:
                status = status.copy()
            status[message.rows[~keep]] = STATUS["implausible_jump"]
            rejected["implausible_jump"] = rejected.get("implausible_jump", 0) + int(np.count_nonzero(~keep))
            messages[name] = DecodedMessage(
                name=name,
                rows=message.rows[keep],
                t_ns=message.t_ns[keep],
                signals={k: v[keep] for k, v in message.signals.items()},
            )
        if status is batch.status:
            return batch
        return dataclasses.replace(batch, messages=messages, status=status, rejected=rejected)
