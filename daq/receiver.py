"""The live receive path: a thread that only reads the bus and enqueues, never blocked by sinks.

Frames go into a bounded :class:`FrameQueue`; when it is full the frame is counted in ``overflow``
(never silently dropped). The processing side drains the queue in batches with :meth:`Receiver.drain`.

When the bus fails (interface down, adapter unplugged) and a ``reopen`` function is given, the
thread closes the bus and reopens it with exponential :class:`Backoff` until it succeeds; each such
outage is a :class:`BusGap` in :attr:`Receiver.gaps`, and each success counts in ``reconnects``.
Without ``reopen`` the first failure ends the thread with the exception in :attr:`Receiver.error`.

Frames that reached the bus before a failure or before the stop are not lost: SocketCAN reports an
interface that went down once (``ENETDOWN``) and keeps the frames queued before it, so the thread
salvages them (reads without waiting) before it closes the bus, and likewise when told to stop.
"""

from __future__ import annotations

import contextlib
import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass

import can

from model.errors import Lgp30Error, ParameterError

#: what a failing bus raises from ``recv`` (python-can wraps OSError in CanOperationError)
BUS_FAILURES = (can.CanError, OSError, ValueError)


class FrameQueue:
    """A bounded FIFO of frames from one producer thread to one consumer thread, no lock per frame.

    ``queue.Queue`` takes its lock and notifies a condition on every put and get: at 20 k frames/s
    that was about a sixth of a core in the logger's process (py-spy). Here a put is a ``deque.append``
    (atomic in CPython) and the consumer waits on an event, set by the put that finds the queue empty.

    Parameters
    ----------
    capacity : int
        Most frames held.
    """

    def __init__(self, capacity: int) -> None:
        self.capacity = capacity
        self._items: deque[can.Message] = deque()
        self._ready = threading.Event()

    def __len__(self) -> int:
        return len(self._items)

    def put(self, item: can.Message) -> bool:
        """Append ``item`` unless the queue is full (the producer thread only).

        Parameters
        ----------
        item : can.Message
            The frame.

        Returns
        -------
        bool
            Whether it was appended.
        """
        items = self._items
        if len(items) >= self.capacity:
            return False
        items.append(item)
        if len(items) == 1:  # it was empty: the consumer may be waiting
            self._ready.set()
        return True

    def take(self, max_items: int, wait_s: float) -> list[can.Message]:
        """Up to ``max_items`` frames, oldest first, waiting at most ``wait_s`` for one (the consumer
        thread only).

        Parameters
        ----------
        max_items : int
            Most frames to take.
        wait_s : float
            Longest wait while the queue is empty [s].

        Returns
        -------
        list of can.Message
            The frames (empty if none came).
        """
        items = self._items
        if not items:
            self._ready.clear()
            if not items and not self._ready.wait(wait_s):  # a put after the clear sets it again
                return []
        popleft = items.popleft
        return [popleft() for _ in range(min(len(items), max_items))]


@dataclass(frozen=True)
class Backoff:
    """Delays between reopen attempts: ``first_s``, times ``factor`` per attempt, at most ``max_s`` [s].

    Parameters
    ----------
    first_s : float, optional
        Delay before the first attempt [s].
    factor : float, optional
        Growth of the delay per attempt [-], at least 1.
    max_s : float, optional
        Longest delay [s].

    Raises
    ------
    model.errors.ParameterError
        Unless 0 < ``first_s`` <= ``max_s`` and ``factor`` >= 1.
    """

    first_s: float = 0.1
    factor: float = 2.0
    max_s: float = 2.0

    def __post_init__(self) -> None:
        if not 0 < self.first_s <= self.max_s:
            raise ParameterError(f"backoff: first_s = {self.first_s} (expected 0 < first_s <= max_s)")
        if not self.factor >= 1:
            raise ParameterError(f"backoff: factor = {self.factor} (expected >= 1)")

    def delay_s(self, attempt: int) -> float:
        """Wait before reopen attempt ``attempt`` [s].

        Parameters
        ----------
        attempt : int
            The attempt (0, 1, ...).

        Returns
        -------
        float
            The delay [s].
        """
        return min(self.max_s, self.first_s * self.factor**attempt)


@dataclass(frozen=True)
class BusGap:
    """An outage: from the failed receive to the reopened bus, wall clock [ns since 1970].

    The same clock as SocketCAN's receive timestamps, so frames never fall inside a gap.

    Parameters
    ----------
    start_ns : int
        Time of the failed receive [ns since 1970].
    end_ns : int
        Time the bus was back, or the receiver stopped [ns since 1970].
    reason : str
        The failure, in one line.
    attempts : int
        Reopen attempts made.
    recovered : bool
        Whether the bus was reopened.
    """

    start_ns: int
    end_ns: int
    reason: str
    attempts: int
    recovered: bool

    @property
    def duration_s(self) -> float:
        """Length of the outage [s]."""
        return (self.end_ns - self.start_ns) / 1e9

    def as_dict(self) -> dict[str, int | float | str]:
        """The gap as a JSON object of the summary.

        Returns
        -------
        dict of str to int, float or str
            The fields and ``duration_s`` [s] (rounded to 1 ms).
        """
        return {
            "start_ns": self.start_ns,
            "end_ns": self.end_ns,
            "duration_s": round(self.duration_s, 3),
            "reason": self.reason,
            "attempts": self.attempts,
            "recovered": self.recovered,
        }


class Receiver:
    """Reads ``bus`` on its own thread into a bounded queue of ``capacity`` frames.

    Parameters
    ----------
    bus : can.BusABC
        The open bus.
    capacity : int, optional
        Queue length [frames].
    reopen : callable, optional
        Opens the bus again after a failure (raises :class:`Lgp30Error` while it cannot);
        None: a failure ends the thread.
    backoff : Backoff, optional
        Delays between reopen attempts.
    on_event : callable, optional
        Called from the receive thread with one line per outage and per reconnect.
    clock_ns : callable, optional
        Wall clock of the gaps [ns since 1970].
    salvage_s : float, optional
        Longest time spent taking the frames still queued in the bus at a failure or stop [s].
    """

    def __init__(
        self,
        bus: can.BusABC,
        capacity: int = 1_000_000,
        *,
        reopen: Callable[[], can.BusABC] | None = None,
        backoff: Backoff | None = None,
        on_event: Callable[[str], None] | None = None,
        clock_ns: Callable[[], int] = time.time_ns,
        salvage_s: float = 0.5,
    ) -> None:
        if not salvage_s >= 0:
            raise ParameterError(f"receiver: salvage_s = {salvage_s} (expected >= 0 s)")
        self.bus = bus
        self.queue = FrameQueue(capacity)
        self.overflow = 0
        self.received = 0
        self.error: BaseException | None = None
        self.gaps: list[BusGap] = []
        self.reconnects = 0
        self.reopen = reopen
        self.backoff = Backoff() if backoff is None else backoff
        self.on_event = on_event
        self._clock_ns = clock_ns
        self.salvage_s = salvage_s
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="lgp30-receiver", daemon=True)

    def start(self) -> Receiver:
        """Start the receive thread.

        Returns
        -------
        Receiver
            This receiver.
        """
        self._thread.start()
        return self

    def _run(self) -> None:
        while not self._stop.is_set():
            try:
                msg = self.bus.recv(timeout=0.05)
            except BUS_FAILURES as exc:  # interface gone: reported, not raised here
                failed_ns = self._clock_ns()
                self._salvage()
                if self.reopen is None:
                    self.error = exc
                    return
                if not self._reconnect(exc, failed_ns):
                    return
                continue
            if msg is not None:
                self._enqueue(msg)
        self._salvage()  # what reached the bus before the stop

    def _enqueue(self, msg: can.Message) -> None:
        self.received += 1
        if not self.queue.put(msg):
            self.overflow += 1

    def _salvage(self) -> None:
        """Take the frames the bus still holds, without waiting, for at most ``salvage_s``."""
        deadline = time.monotonic() + self.salvage_s
        while time.monotonic() < deadline:
            try:
                msg = self.bus.recv(timeout=0.0)
            except BUS_FAILURES:
                return
            if msg is None:
                return
            self._enqueue(msg)

    def _reconnect(self, failure: BaseException, start_ns: int) -> bool:
        """Close the bus and reopen it with backoff; False if stopped first (the gap ends unrecovered)."""
        reason = " ".join(str(failure).split()) or type(failure).__name__
        self._event(f"bus lost ({reason}); reconnecting")
        self._close_bus()
        attempt = 0
        while not self._stop.wait(self.backoff.delay_s(attempt)):
            attempt += 1
            try:
                self.bus = self.reopen()  # type: ignore[misc]  # only called with reopen set
            except Lgp30Error:
                continue
            gap = BusGap(start_ns, self._clock_ns(), reason, attempt, recovered=True)
            self.gaps.append(gap)
            self.reconnects += 1
            self._event(f"bus back after {gap.duration_s:.3f} s (reconnect {self.reconnects})")
            return True
        self.gaps.append(BusGap(start_ns, self._clock_ns(), reason, attempt, recovered=False))
        return False

    def _close_bus(self) -> None:
        with contextlib.suppress(Exception):  # a dead bus may fail to close in any driver-specific way
            self.bus.shutdown()

    def _event(self, line: str) -> None:
        if self.on_event is not None:
            self.on_event(line)

    def drain(self, max_frames: int = 65536, wait_s: float = 0.05) -> list[can.Message]:
        """Up to ``max_frames`` queued frames, waiting at most ``wait_s`` for the first.

        Parameters
        ----------
        max_frames : int, optional
            Most frames to take.
        wait_s : float, optional
            Longest wait for the first frame [s].

        Returns
        -------
        list of can.Message
            The frames, in the order received (empty if none came).
        """
        return self.queue.take(max_frames, wait_s)

    @property
    def alive(self) -> bool:
        """Whether the receive thread is running."""
        return self._thread.is_alive()

    def stop(self, timeout_s: float | None = None) -> None:
        """Stop reading after the salvage, waiting at most ``timeout_s`` (default ``salvage_s`` + 1 s).

        Parameters
        ----------
        timeout_s : float, optional
            Longest wait for the thread to end [s].
        """
        self._stop.set()
        deadline = time.monotonic() + (self.salvage_s + 1.0 if timeout_s is None else timeout_s)
        if self._thread.is_alive():
            self._thread.join(max(0.0, deadline - time.monotonic()))
