"""Hand-built recordings for the replay tests, and a virtual-bus listener that collects what arrives."""

from __future__ import annotations

import itertools
from pathlib import Path
from types import SimpleNamespace

import can
import numpy as np
import pytest
from mcap_ros2.writer import Writer as Ros2Writer

from daq import msg
from daq.mcapio import Recorder
from daq.mcapio.msgdef import MessageRegistry
from daq.records import FrameBatch

#: recorded time of the first frame: 2009-01-01T00:00:00Z + 1 ms [ns]
T0_NS = 1_230_768_000 * 10**9 + 1_000_000
FIXTURES = Path(__file__).resolve().parents[1] / "fixtures"
_channels = itertools.count()


def rig_like(duration_s: float, t0_ns: int = T0_NS) -> FrameBatch:
    """0x100 every 1 ms, 0x110 every 10 ms (after the 0x100 of that ms), 0x131 every 1 s; counter payloads.

    Byte 0..3 of the payload hold the frame's index (little endian), byte 7 its ID's low byte.
    """
    rows = []
    for ms in range(round(duration_s * 1000)):
        rows.append((ms, 0x100))
        if ms % 10 == 0:
            rows.append((ms, 0x110))
        if ms % 1000 == 0:
            rows.append((ms, 0x131))
    n = len(rows)
    data = np.zeros((n, 8), np.uint8)
    data[:, :4] = np.arange(n, dtype="<u4").view(np.uint8).reshape(n, 4)
    data[:, 7] = [can_id & 0xFF for _, can_id in rows]
    return FrameBatch(
        t_ns=np.array([t0_ns + ms * 1_000_000 for ms, _ in rows], np.int64),
        arbitration_id=np.array([can_id for _, can_id in rows], np.uint32),
        is_extended=np.zeros(n, bool),
        is_remote=np.zeros(n, bool),
        is_error=np.zeros(n, bool),
        dlc=np.full(n, 8, np.uint8),
        data=data,
    )


def odd_frames(t0_ns: int = T0_NS) -> FrameBatch:
    """An extended, a remote, an error and a short frame, 2 ms apart."""
    data = np.zeros((4, 8), np.uint8)
    data[0, :8] = np.arange(1, 9)
    data[3, :3] = [0xAA, 0xBB, 0xCC]
    return FrameBatch(
        t_ns=t0_ns + np.arange(4, dtype=np.int64) * 2_000_000,
        arbitration_id=np.array([0x1ABCDEF0, 0x120, 0x0, 0x7FF], np.uint32),
        is_extended=np.array([True, False, False, False]),
        is_remote=np.array([False, True, False, False]),
        is_error=np.array([False, False, True, False]),
        dlc=np.array([8, 4, 8, 3], np.uint8),
        data=data,
    )


def concat(*batches: FrameBatch) -> FrameBatch:
    return FrameBatch(
        **{
            name: np.concatenate([getattr(b, name) for b in batches])
            for name in FrameBatch.__dataclass_fields__
        }
    )


def write_recording(path: Path, batch: FrameBatch, channel: str = "vcan0", **recorder) -> Path:
    """``batch`` recorded by our Recorder on ``/can/<channel>``."""
    with Recorder(path, can_channel=channel, **recorder) as recorder_:
        recorder_.write_frames(batch)
    return path


def write_two_topics(path: Path, n: int) -> list[tuple[str, int, int]]:
    """A foreign (mcap-ros2) file with ``/can/a`` (even ms) and ``/can/b`` (odd ms): (topic, t_ns, id)."""
    schema_text = MessageRegistry(msg.definition_text).schema_text("can_msgs/msg/Frame")
    written = []
    with open(path, "wb") as f:
        writer = Ros2Writer(f, chunk_size=4096)
        schema = writer.register_msgdef("can_msgs/msg/Frame", schema_text)
        for i in range(n):
            topic, t_ns = ("/can/a" if i % 2 == 0 else "/can/b"), T0_NS + i * 1_000_000
            frame = {
                "header": {"stamp": {"sec": t_ns // 10**9, "nanosec": t_ns % 10**9}, "frame_id": topic[5:]},
                "id": 0x200 + i % 2,
                "is_rtr": False,
                "is_extended": False,
                "is_error": False,
                "dlc": 2,
                "data": bytes([i % 256, i // 256, 0, 0, 0, 0, 0, 0]),
            }
            writer.write_message(topic, schema, frame, log_time=t_ns, publish_time=t_ns)
            written.append((topic, t_ns, 0x200 + i % 2))
        writer.finish()
    return written


class Collector:
    """A bus on a fresh virtual channel and a second bus on it whose received frames are drained."""

    def __init__(self, preserve_timestamps: bool = True):
        self.channel = f"replay-test-{next(_channels)}"
        self.sender = can.Bus(
            interface="virtual",
            channel=self.channel,
            preserve_timestamps=preserve_timestamps,
            ignore_config=True,
        )
        self.receiver = can.Bus(interface="virtual", channel=self.channel, ignore_config=True)

    def drain(self) -> list[can.Message]:
        received = []
        while (message := self.receiver.recv(0)) is not None:
            received.append(message)
        return received

    def close(self) -> None:
        self.sender.shutdown()
        self.receiver.shutdown()


def expected_messages(batch: FrameBatch) -> list[tuple]:
    """(timestamp, id, extended, remote, error, dlc, data) of each frame, as a replay must send it."""
    return [
        (
            int(t) / 10**9,  # correctly rounded, as the replay stamps it
            int(i),
            bool(x),
            bool(r),
            bool(e),
            int(d),
            b"" if r else bytes(row[: int(d)]),
        )
        for t, i, x, r, e, d, row in zip(
            batch.t_ns,
            batch.arbitration_id,
            batch.is_extended,
            batch.is_remote,
            batch.is_error,
            batch.dlc,
            batch.data,
            strict=True,
        )
    ]


def as_messages(batch: FrameBatch, **extra: object) -> list[can.Message]:
    """The frames of ``batch`` as python-can messages (:func:`expected_messages`, plus ``extra``)."""
    return [
        can.Message(
            timestamp=t,
            arbitration_id=i,
            is_extended_id=x,
            is_remote_frame=r,
            is_error_frame=e,
            dlc=d,
            data=data,
            **extra,
        )
        for t, i, x, r, e, d, data in expected_messages(batch)
    ]


def as_tuples(messages: list[can.Message]) -> list[tuple]:
    return [
        (
            m.timestamp,
            m.arbitration_id,
            m.is_extended_id,
            m.is_remote_frame,
            m.is_error_frame,
            m.dlc,
            bytes(m.data),
        )
        for m in messages
    ]


@pytest.fixture
def build() -> SimpleNamespace:
    """The builders of this module (test modules cannot import conftest under importlib)."""
    return SimpleNamespace(
        rig_like=rig_like,
        odd_frames=odd_frames,
        concat=concat,
        write_recording=write_recording,
        write_two_topics=write_two_topics,
        expected=expected_messages,
        as_messages=as_messages,
        as_tuples=as_tuples,
        T0_NS=T0_NS,
        FIXTURES=FIXTURES,
    )


@pytest.fixture
def collector():
    made: list[Collector] = []

    def make(preserve_timestamps: bool = True) -> Collector:
        made.append(Collector(preserve_timestamps))
        return made[-1]

    yield make
    for c in made:
        c.close()
