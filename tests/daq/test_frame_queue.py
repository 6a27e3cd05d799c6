"""The receive queue: order, its bound counted as overflow, no lost wake-up between two threads."""

from __future__ import annotations

import threading

import can

from daq.receiver import FrameQueue, Receiver


class FiniteBus:
    """Gives ``count`` frames, then fails as an interface that went down (the receive thread ends)."""

    def __init__(self, count: int) -> None:
        self.left = count

    def recv(self, timeout: float | None = None) -> can.Message:
        if not self.left:
            raise can.CanOperationError("Failed to receive: Network is down")
        self.left -= 1
        return _frame(0x100 + self.left)

    def shutdown(self) -> None:
        pass


def _frame(n: int) -> can.Message:
    return can.Message(arbitration_id=n & 0x7FF, data=n.to_bytes(4, "little"), is_extended_id=False)


def test_frames_come_out_in_order_at_most_max_items_at_a_time():
    frames = FrameQueue(capacity=10)
    items = [_frame(n) for n in range(5)]
    assert all(frames.put(m) for m in items)
    assert frames.take(3, wait_s=0.0) == items[:3]
    assert frames.take(3, wait_s=0.0) == items[3:]
    assert frames.take(3, wait_s=0.0) == [] and len(frames) == 0


def test_a_full_queue_refuses_and_the_receiver_counts_the_rest_as_overflow():
    frames = FrameQueue(capacity=2)
    assert [frames.put(_frame(n)) for n in range(3)] == [True, True, False]
    receiver = Receiver(FiniteBus(5), capacity=2).start()
    receiver.stop(timeout_s=30)  # the bus fails after its frames: the thread ends by itself
    assert (receiver.received, receiver.overflow) == (5, 3)
    assert [m.arbitration_id for m in receiver.drain(wait_s=0.0)] == [0x104, 0x103]


def test_a_waiting_consumer_wakes_for_a_put_into_the_empty_queue():
    """In lockstep, each put finds the queue empty, most often with the consumer already waiting;
    every take waits up to 30 s, so an empty one is a put it did not wake for."""
    frames = FrameQueue(capacity=10)
    taken = threading.Event()

    def produce() -> None:
        for n in range(200):
            frames.put(_frame(n))
            taken.wait(timeout=30.0)
            taken.clear()

    producer = threading.Thread(target=produce, daemon=True)
    producer.start()
    batches = []
    for _ in range(200):
        batches.append(frames.take(10, wait_s=30.0))
        taken.set()
    producer.join(timeout=60.0)
    assert [[int.from_bytes(m.data, "little") for m in b] for b in batches] == [[n] for n in range(200)]


def test_frames_put_by_a_thread_all_come_out_in_order():
    """Every take waits up to 30 s: an empty one would be a put the consumer did not wake for."""
    total = 100_000
    frames = FrameQueue(capacity=total)
    producer = threading.Thread(target=lambda: [frames.put(_frame(n)) for n in range(total)])
    received: list[can.Message] = []
    empty_takes = 0
    producer.start()
    while len(received) < total:
        batch = frames.take(4096, wait_s=30.0)
        empty_takes += not batch
        received += batch
    producer.join()
    assert empty_takes == 0
    assert [int.from_bytes(m.data, "little") for m in received] == list(range(total))
