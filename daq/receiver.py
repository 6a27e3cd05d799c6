"""The live receive path: a thread that only reads the bus and enqueues, never blocked by sinks.

Frames go into a bounded queue; when it is full the frame is counted in ``overflow`` (never silently
dropped). The processing side drains the queue in batches with :meth:`Receiver.drain`.
"""

from __future__ import annotations

import queue
import threading
import time

import can
import numpy as np

from daq.records import FrameBatch


def frames_to_batch(messages: list[can.Message]) -> FrameBatch:
    """Columns of a list of python-can messages (timestamps in seconds -> integer ns)."""
    n = len(messages)
    data = np.zeros((n, 8), np.uint8)
    for i, m in enumerate(messages):
        payload = bytes(m.data[:8])
        data[i, : len(payload)] = np.frombuffer(payload, np.uint8)
    return FrameBatch(
        t_ns=np.array([round(m.timestamp * 1e9) for m in messages], np.int64),
        arbitration_id=np.array([m.arbitration_id for m in messages], np.uint32),
        is_extended=np.array([m.is_extended_id for m in messages], bool),
        is_remote=np.array([m.is_remote_frame for m in messages], bool),
        is_error=np.array([m.is_error_frame for m in messages], bool),
        dlc=np.array([min(m.dlc, 255) for m in messages], np.uint8),
        data=data,
    )


class Receiver:
    """Reads ``bus`` on its own thread into a bounded queue of ``capacity`` frames."""

    def __init__(self, bus: can.BusABC, capacity: int = 1_000_000) -> None:
        self.bus = bus
        self.queue: queue.Queue[can.Message] = queue.Queue(maxsize=capacity)
        self.overflow = 0
        self.received = 0
        self.error: BaseException | None = None
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="lgp30-receiver", daemon=True)

    def start(self) -> Receiver:
        self._thread.start()
        return self

    def _run(self) -> None:
        put = self.queue.put_nowait
        try:
            while not self._stop.is_set():
                msg = self.bus.recv(timeout=0.05)
                if msg is None:
                    continue
                self.received += 1
                try:
                    put(msg)
                except queue.Full:
                    self.overflow += 1
        except (can.CanError, OSError, ValueError) as exc:  # interface gone: reported, not raised here
            self.error = exc

    def drain(self, max_frames: int = 65536, wait_s: float = 0.05) -> list[can.Message]:
        """Up to ``max_frames`` queued frames, waiting at most ``wait_s`` for the first."""
        out: list[can.Message] = []
        try:
            out.append(self.queue.get(timeout=wait_s))
        except queue.Empty:
            return out
        get = self.queue.get_nowait
        try:
            while len(out) < max_frames:
                out.append(get())
        except queue.Empty:
            pass
        return out

    @property
    def alive(self) -> bool:
        return self._thread.is_alive()

    def stop(self, timeout_s: float = 1.0) -> None:
        """Stop reading (the queue keeps what was received)."""
        self._stop.set()
        deadline = time.monotonic() + timeout_s
        if self._thread.is_alive():
            self._thread.join(max(0.0, deadline - time.monotonic()))
