"""The live logger loop: receive thread -> batches -> pipeline, until told to stop.

Used by ``lgp30 run`` (with the rig in a thread on the same virtual bus) and ``lgp30 log`` (a rig or
an ECU in another process). SIGINT and SIGTERM stop the loop cleanly: the remaining frames are
processed, the recording is finished and the summary printed. With ``reopen`` the receiver survives
the interface going away (see :mod:`daq.receiver`); :func:`checked_bus` turns a bus that opened
but cannot receive (a SocketCAN interface that is down) into a one-line :class:`BusError`.
"""

from __future__ import annotations

import gc
import os
import signal
import socket
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager

import can

from bridge.bus import bus_error
from bridge.frames import frames_from_messages
from daq.pipeline import Pipeline
from daq.receiver import Backoff, Receiver

#: kernel receive buffer asked for on socket buses [bytes]: about 10^4 frames, 8 s of the rig's traffic
RECEIVE_BUFFER_BYTES = 8 << 20
#: Linux's SO_RCVBUFFORCE (asm-generic/socket.h; the socket module lacks it): above rmem_max, root only
SO_RCVBUFFORCE = 33


def checked_bus(bus: can.BusABC, interface: str, channel: str | None) -> can.BusABC:
    """``bus`` after checking its socket (if it has one) for a pending error, with a large receive buffer.

    SocketCAN binds to an interface that is down and reports ENETDOWN only as the socket's pending
    error; that error (read and cleared with SO_ERROR) is raised here as a BusError, the bus closed.

    Parameters
    ----------
    bus : can.BusABC
        The bus just opened.
    interface : str
        Its python-can interface (for the error message).
    channel : str or None
        Its channel (for the error message).

    Returns
    -------
    can.BusABC
        ``bus`` itself.

    Raises
    ------
    bridge.errors.BusError
        If the socket has a pending error.
    """
    sock = getattr(bus, "socket", None)
    if not isinstance(sock, socket.socket):
        return bus
    code = sock.getsockopt(socket.SOL_SOCKET, socket.SO_ERROR)
    if code:
        bus.shutdown()
        raise bus_error(OSError(code, os.strerror(code)), interface, channel)
    try:
        sock.setsockopt(socket.SOL_SOCKET, SO_RCVBUFFORCE, RECEIVE_BUFFER_BYTES)
    except OSError:  # not root: as much as net.core.rmem_max allows
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, RECEIVE_BUFFER_BYTES)
    return bus


@contextmanager
def stop_on_signals(stop: threading.Event) -> Iterator[None]:
    """Set ``stop`` on SIGINT/SIGTERM (main thread only) instead of raising.

    Parameters
    ----------
    stop : threading.Event
        The event the signals set.

    Yields
    ------
    None
        While the context is entered; the previous handlers are restored on leaving.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}

    def handler(signum: int, frame: object) -> None:
        stop.set()

    for s in previous:
        signal.signal(s, handler)
    try:
        yield
    finally:
        for s, h in previous.items():
            signal.signal(s, h)


def log_bus(
    bus: can.BusABC,
    pipeline: Pipeline,
    *,
    stop: threading.Event,
    duration_s: float | None = None,
    expected_frames: Callable[[], int | None] | None = None,
    batch_frames: int = 65536,
    reopen: Callable[[], can.BusABC] | None = None,
    backoff: Backoff | None = None,
    on_event: Callable[[str], None] | None = None,
) -> Receiver:
    """Receive from ``bus`` and feed ``pipeline`` until ``stop`` is set or ``duration_s`` has passed.

    The objects that exist when the loop starts (modules, the model, the sinks) are frozen out of the
    garbage collector while it runs: a full collection over them would pause the loop for up to
    ~0.3 s, and none of them becomes cyclic garbage meanwhile.

    Parameters
    ----------
    bus : can.BusABC
        The bus to receive from.
    pipeline : daq.pipeline.Pipeline
        The pipeline the frames go to.
    stop : threading.Event
        Ends the loop once set (the frames received so far are processed).
    duration_s : float, optional
        Longest time to log [s]; None for no limit.
    expected_frames : callable, optional
        In-process runs: returns the number of frames the sender has sent once it is done (None while
        it runs); the loop then ends as soon as that many frames were received.
    batch_frames : int, optional
        Most frames handed to the pipeline at once.
    reopen : callable, optional
        Goes to the :class:`Receiver`: the loop then outlives bus failures; without it the loop ends
        at the first one (``receiver.error``).
    backoff : daq.receiver.Backoff, optional
        Goes to the :class:`Receiver`: the delays between reopening attempts.
    on_event : callable, optional
        Goes to the :class:`Receiver`: called with the text of each bus event.

    Returns
    -------
    daq.receiver.Receiver
        The stopped receiver (counts, gaps, error).
    """
    gc.freeze()
    receiver = Receiver(bus, reopen=reopen, backoff=backoff, on_event=on_event).start()
    deadline = None if duration_s is None else time.monotonic() + duration_s
    recorded_gaps = 0
    try:
        while True:
            batch = receiver.drain(batch_frames)
            recorded_gaps = _record_gaps(receiver, pipeline, recorded_gaps)
            if batch:
                pipeline.process(frames_from_messages(batch))
            else:
                pipeline.poll()
            if deadline is not None and time.monotonic() >= deadline:
                break
            if stop.is_set() and not batch:
                break
            if expected_frames is not None:
                target = expected_frames()
                if target is not None and receiver.received >= target and not receiver.queue:
                    break
            if receiver.error is not None and not batch:
                break
    finally:
        receiver.stop()
        rest = receiver.drain(batch_frames, wait_s=0.0)
        while rest:
            pipeline.process(frames_from_messages(rest))
            rest = receiver.drain(batch_frames, wait_s=0.0)
        _record_gaps(receiver, pipeline, recorded_gaps)
        pipeline.stats.queue_overflow = receiver.overflow
        gc.unfreeze()
    return receiver


def _record_gaps(receiver: Receiver, pipeline: Pipeline, recorded: int) -> int:
    """Hand the receiver's new bus gaps to the pipeline as events (in the main thread); returns the count."""
    gaps = receiver.gaps[recorded:]
    for gap in gaps:
        outcome = "reconnected" if gap.recovered else "not reconnected"
        text = f"bus gap of {gap.duration_s:.3f} s ({gap.reason}); {outcome} after {gap.attempts} attempt(s)"
        pipeline.event(gap.end_ns, "WARN", text)
    return recorded + len(gaps)


def reconnect_summary(receiver: Receiver) -> dict:
    """``bus_reconnects`` and ``bus_gaps`` of the summary JSON.

    Parameters
    ----------
    receiver : daq.receiver.Receiver
        The receiver of the run.

    Returns
    -------
    dict
        The two entries.
    """
    return {"bus_reconnects": receiver.reconnects, "bus_gaps": [gap.as_dict() for gap in receiver.gaps]}
