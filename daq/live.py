"""The live logger loop: receive thread -> batches -> pipeline, until told to stop.

Used by ``lgp30 run`` (with the rig in a thread on the same virtual bus) and ``lgp30 log`` (a rig or
an ECU in another process). SIGINT and SIGTERM stop the loop cleanly: the remaining frames are
processed, the recording is finished and the summary printed.
"""

from __future__ import annotations

import signal
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager

import can

from daq.pipeline import Pipeline
from daq.receiver import Receiver, frames_to_batch


@contextmanager
def stop_on_signals(stop: threading.Event) -> Iterator[None]:
    """Set ``stop`` on SIGINT/SIGTERM (main thread only) instead of raising."""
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
) -> Receiver:
    """Receive from ``bus`` and feed ``pipeline`` until ``stop`` is set or ``duration_s`` has passed.

    ``expected_frames`` (in-process runs) returns the number of frames the sender has sent once it is
    done (None while it runs); the loop then ends as soon as that many frames were received.
    """
    receiver = Receiver(bus).start()
    deadline = None if duration_s is None else time.monotonic() + duration_s
    try:
        while True:
            batch = receiver.drain(batch_frames)
            if batch:
                pipeline.process(frames_to_batch(batch))
            else:
                pipeline.poll()
            if deadline is not None and time.monotonic() >= deadline:
                break
            if stop.is_set() and not batch:
                break
            if expected_frames is not None:
                target = expected_frames()
                if target is not None and receiver.received >= target and receiver.queue.empty():
                    break
            if receiver.error is not None and not batch:
                break
    finally:
        receiver.stop()
        rest = receiver.drain(batch_frames, wait_s=0.0)
        while rest:
            pipeline.process(frames_to_batch(rest))
            rest = receiver.drain(batch_frames, wait_s=0.0)
        pipeline.stats.queue_overflow = receiver.overflow
    return receiver
