"""The publisher (counters, timestamps, pacing, send errors), the message schedule and the hand-over bus."""

from __future__ import annotations

import errno
import time
from collections import defaultdict

import can
import numpy as np
import pytest
from stepping_clock import SteppingClock

from bridge.bus import open_bus
from bridge.dbc import cycle_time_ns
from bridge.errors import BusError, EncodeError
from bridge.frames import frames_from_messages
from bridge.handover import HandOverBus
from bridge.publisher import Publisher, Schedule
from model.errors import ParameterError
from sensors.torque import TorqueBridgeReading

STEP_NS = 1_000_000  # 1 kHz physics


class RecordingBus(can.BusABC):
    """A bus that keeps what it is given and when (monotonic ns)."""

    def __init__(self, fail_with: can.CanOperationError | None = None) -> None:
        super().__init__(channel="recording")
        self.channel_info = "recording"
        self.sent: list[can.Message] = []
        self.sent_at_ns: list[int] = []
        self.fail_with = fail_with

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        if self.fail_with is not None:
            raise self.fail_with
        self.sent_at_ns.append(time.perf_counter_ns())
        self.sent.append(msg)

    def _recv_internal(self, timeout):
        return None, False


def _values(codec, name: str) -> dict[str, float]:
    """Mid-range values of every signal but the Counter."""
    return {
        s.name: (s.raw_min + s.raw_max) // 2 * s.scale + s.offset
        for s in codec[name].signals
        if s.name != "Counter"
    }


def _publish_one_second(codec, bus) -> Publisher:
    publisher = Publisher(bus, realtime=False, codec=codec, epoch_ns=0)
    schedule = Schedule.from_database(STEP_NS)
    for t_ns in range(0, 1_000_000_000, STEP_NS):
        for name in schedule.due(t_ns):
            publisher.send(name, _values(codec, name), t_ns)
    return publisher


def _drain(bus) -> list[can.Message]:
    received = []
    while (message := bus.recv(0)) is not None:
        received.append(message)
    return received


def test_fast_mode_cycle_times_equal_the_dbc(db, codec, monkeypatch):
    def no_waiting(*args):
        raise AssertionError("fast mode waited for a deadline")

    monkeypatch.setattr("bridge.publisher.wait_until", no_waiting)  # fast mode never waits
    sender, receiver = open_bus(channel="pub-fast"), open_bus(channel="pub-fast")
    try:
        publisher = _publish_one_second(codec, sender)
        received = _drain(receiver)
    finally:
        sender.shutdown()
        receiver.shutdown()
    assert publisher.max_late_ns == 0
    by_id = defaultdict(list)
    for message in received:
        by_id[message.arbitration_id].append(message)
    assert publisher.frames_sent == len(received) == 1000 + 10 + 100 + 100 + 10 + 1
    assert publisher.send_errors == 0
    for message in db.messages:
        frames = by_id[message.frame_id]
        t_ns = np.array([round(m.timestamp * 1e9) for m in frames])
        assert t_ns[0] == 0
        assert set(np.diff(t_ns).tolist()) <= {cycle_time_ns(message)}
        assert len(frames) == 1_000_000_000 // cycle_time_ns(message)
        counters = [db.decode_message(message.frame_id, f.data)["Counter"] for f in frames]
        assert counters == [k % 16 for k in range(len(frames))]


def test_fast_mode_is_deterministic(codec):
    runs = []
    for _ in range(2):
        bus = RecordingBus()
        _publish_one_second(codec, bus)
        runs.append([(m.arbitration_id, bytes(m.data), m.timestamp) for m in bus.sent])
        bus.shutdown()
    assert runs[0] == runs[1]


def test_frame_carries_the_codec_bytes_and_the_epoch_stamp(codec):
    bus = RecordingBus()
    publisher = Publisher(bus, realtime=False, codec=codec, epoch_ns=1_700_000_000_000_000_000)
    values = _values(codec, "RadarSpeed")
    publisher.send("RadarSpeed", values, 0)
    publisher.send("RadarSpeed", values, 10_000_000)
    bus.shutdown()
    assert bytes(bus.sent[1].data) == codec.encode("RadarSpeed", values | {"Counter": 1})
    assert bus.sent[1].arbitration_id == 0x110 and not bus.sent[1].is_extended_id
    # float seconds near 1.7e9 s resolve about 0.24 us, so the interval is exact only to that
    assert bus.sent[1].timestamp - bus.sent[0].timestamp == pytest.approx(0.010, abs=1e-6)


def test_counter_is_the_publishers_job(codec):
    bus = RecordingBus()
    publisher = Publisher(bus, realtime=False, codec=codec, epoch_ns=0)
    with pytest.raises(EncodeError, match="Counter is added by the publisher"):
        publisher.send("RadarSpeed", _values(codec, "RadarSpeed") | {"Counter": 3}, 0)
    bus.shutdown()


def test_a_reading_sends_the_frame_of_its_values_by_name(codec):
    # TorqueBridge has its Counter in the middle (bits 28..31): the fields go round it, in DBC order
    reading = TorqueBridgeReading(-2, True, False, False, 10.0, 28.5)
    values = dict(
        BridgeCounts=-2,
        Overrange=1,
        ShuntCalActive=0,
        ExcitationFault=0,
        ExcitationSense=10.0,
        ExcitationCurrent=28.5,
    )
    bus = RecordingBus()
    publisher = Publisher(bus, realtime=False, codec=codec, epoch_ns=0)
    assert publisher.send_reading("TorqueBridge", reading, 0)
    publisher.send("TorqueBridge", values, 1_000_000)
    assert publisher.send_reading("TorqueBridge", reading, 2_000_000)
    bus.shutdown()
    frames = [bytes(m.data) for m in bus.sent]
    assert frames == [codec.encode("TorqueBridge", values | {"Counter": k}) for k in range(3)]
    assert frames[2] == bytes([0xFE, 0xFF, 0xFF, 0x21, 0x50, 0xC3, 0x22, 0x0B])


def test_a_reading_of_an_unknown_message_is_refused(codec):
    bus = RecordingBus()
    publisher = Publisher(bus, realtime=False, codec=codec, epoch_ns=0)
    with pytest.raises(EncodeError, match=r"message='Nope'.*TorqueBridge"):
        publisher.send_reading("Nope", TorqueBridgeReading(0, False, False, False, 10.0, 28.5), 0)
    bus.shutdown()
    assert bus.sent == []


def test_full_queue_is_counted_and_the_counter_still_advances(db, codec):
    sender = open_bus(channel="pub-full")
    receiver = open_bus(channel="pub-full", rx_queue_size=1)
    try:
        publisher = Publisher(sender, realtime=False, codec=codec, epoch_ns=0, send_timeout_s=0)
        results = [
            publisher.send("WheelPickup", _values(codec, "WheelPickup"), k * 10_000_000) for k in range(3)
        ]
        assert results == [True, False, False]
        assert (publisher.frames_sent, publisher.send_errors) == (1, 2)
        receiver.recv(0)
        assert publisher.send("WheelPickup", _values(codec, "WheelPickup"), 30_000_000)
        assert db.decode_message(0x120, receiver.recv(0).data)["Counter"] == 3  # the gap shows as 2 lost
    finally:
        sender.shutdown()
        receiver.shutdown()


def test_closed_or_vanished_interface_raises_bus_error(codec):
    bus = open_bus(channel="pub-closed")
    publisher = Publisher(bus, realtime=False, codec=codec, epoch_ns=0)
    bus.shutdown()
    with pytest.raises(BusError, match="cannot send on VirtualBus"):
        publisher.send("TorqueAmpConfig", _values(codec, "TorqueAmpConfig"), 0)

    down = RecordingBus(
        fail_with=can.CanOperationError("Failed to transmit: Network is down", errno.ENETDOWN)
    )
    with pytest.raises(BusError, match="interface is down"):
        Publisher(down, realtime=False, codec=codec, epoch_ns=0).send(
            "TorqueAmpConfig", _values(codec, "TorqueAmpConfig"), 0
        )
    down.shutdown()


class StallingBus(RecordingBus):
    """A bus that stamps each frame with ``clock`` and stalls ``stall_ns`` after frame ``stall_after``."""

    def __init__(self, clock: SteppingClock, stall_after: int, stall_ns: int) -> None:
        super().__init__()
        self.clock, self.stall_after, self.stall_ns = clock, stall_after, stall_ns

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        self.sent_at_ns.append(self.clock.now_ns)
        self.sent.append(msg)
        if len(self.sent) == self.stall_after + 1:
            self.clock.now_ns += self.stall_ns


def test_realtime_sends_at_absolute_deadlines_and_catches_up_after_a_stall(codec, monkeypatch):
    """Deterministic (injected clock; the wall-clock figures are bench P3's): never early, on time
    to the clock's resolution, and a 25 ms stall makes the next frames late without shifting the rest."""
    clock = SteppingClock()
    monkeypatch.setattr(time, "sleep", clock.sleep)
    bus = StallingBus(clock, stall_after=30, stall_ns=25_000_000)
    publisher = Publisher(bus, realtime=True, codec=codec, epoch_ns=0, clock_ns=clock)
    for k in range(101):
        publisher.send("RadarSpeed", _values(codec, "RadarSpeed"), k * 10_000_000)
    bus.shutdown()
    late_ns = np.array(bus.sent_at_ns) - (publisher.start_monotonic_ns + 10_000_000 * np.arange(101))
    assert late_ns.min() >= 0  # never early
    reads = 10 * clock.step_ns  # a few reads of the clock a frame
    on_time = np.r_[0:31, 33:101]
    assert late_ns[on_time].max() <= reads  # on the deadline
    assert 15_000_000 <= late_ns[31] <= 15_000_000 + reads  # due 10 ms into the stall
    assert 5_000_000 <= late_ns[32] <= 5_000_000 + reads  # sent at once: catching up
    assert publisher.max_late_ns == late_ns.max()


def test_schedule_due_messages(db):
    schedule = Schedule.from_database(STEP_NS, db)
    assert schedule.due(0) == tuple(m.name for m in db.messages)
    assert schedule.due(1_000_000) == ("TorqueBridge",)
    assert schedule.due(10_000_000) == ("TorqueBridge", "RadarSpeed", "WheelPickup")
    assert schedule.due(100_000_000) == (
        "TorqueBridge",
        "TorqueAmpConfig",
        "RadarSpeed",
        "WheelPickup",
        "K3GNDisplay",
    )
    counts = defaultdict(int)
    for t_ns in range(0, 2_000_000_000, STEP_NS):
        for name in schedule.due(t_ns):
            counts[name] += 1
    assert dict(counts) == {m.name: 2_000_000_000 // cycle_time_ns(m) for m in db.messages}


def test_schedule_rejects_incompatible_steps():
    with pytest.raises(ParameterError, match="not a positive multiple of step_ns=3000000"):
        Schedule.from_database(3_000_000)
    with pytest.raises(ParameterError, match="step_ns=0"):
        Schedule({"A": 10}, 0)
    with pytest.raises(ParameterError, match="t_ns=1500000"):
        Schedule.from_database(STEP_NS).due(1_500_000)


# the in-process hand-over bus: the batch it gives is the one python-can's messages give


def _columns(batch) -> dict[str, np.ndarray]:
    return {name: getattr(batch, name) for name in batch.__dataclass_fields__}


def _assert_same(got, expected) -> None:
    got, expected = _columns(got), _columns(expected)
    for name, column in expected.items():
        assert got[name].dtype == column.dtype, name
        np.testing.assert_array_equal(got[name], column, err_msg=name)


def test_fast_publisher_hands_over_the_columns_of_its_python_can_messages(codec):
    hand_over, recording = HandOverBus("test"), RecordingBus()
    for bus in (hand_over, recording):
        publisher = _publish_one_second(codec, bus)
        publisher.send_error_frame(999_000_000)  # through python-can's send, in order with the rest
    batch = hand_over.take()
    assert len(batch) == len(recording.sent) == publisher.frames_sent + 1 > 1000
    assert batch.is_error[-1] and not batch.is_error[:-1].any()
    _assert_same(batch, frames_from_messages(recording.sent))
    assert len(hand_over) == 0 and len(hand_over.take()) == 0
    for bus in (hand_over, recording):
        bus.shutdown()


def _send_readings(publisher: Publisher, counts: list[int]) -> None:
    """TorqueBridge readings of ``counts``, a frame sent by values and an error frame among them."""
    for k, count in enumerate(counts):
        publisher.send_reading(
            "TorqueBridge", TorqueBridgeReading(count, k % 2 == 0, False, False, 10.0, 28.5), k * STEP_NS
        )
        if k == 2:
            publisher.send("RadarSpeed", _values(publisher.codec, "RadarSpeed"), k * STEP_NS)
            publisher.send_error_frame(k * STEP_NS)


def test_fast_readings_onto_the_hand_over_bus_are_the_frames_python_can_gets(codec):
    hand_over, recording = HandOverBus("test"), RecordingBus()
    for bus in (hand_over, recording):
        _send_readings(
            Publisher(bus, realtime=False, codec=codec, epoch_ns=1_700_000_000_123_456_789),
            [-2, 0, 5, 8_388_607, -8_388_608],
        )
    batch = hand_over.take()
    assert len(batch) == len(recording.sent) == 7 and hand_over.refused is None
    _assert_same(batch, frames_from_messages(recording.sent))
    for bus in (hand_over, recording):
        bus.shutdown()


def test_a_fast_reading_that_cannot_be_encoded_ends_the_batch_it_is_in(codec):
    counts = [0, 1, 2, 8_388_608, 4]  # BridgeCounts is 24 bits signed: 8_388_608 is out of range
    recording = RecordingBus()
    with pytest.raises(EncodeError) as by_python_can:
        _send_readings(Publisher(recording, realtime=False, codec=codec, epoch_ns=0), counts)
    hand_over = HandOverBus("test")
    _send_readings(Publisher(hand_over, realtime=False, codec=codec, epoch_ns=0), counts)
    batch = hand_over.take()
    assert len(batch) == len(recording.sent) == 5  # three readings, the RadarSpeed and the error frame
    _assert_same(batch, frames_from_messages(recording.sent))
    assert str(hand_over.refused) == str(by_python_can.value)
    assert "TorqueBridge.BridgeCounts" in str(hand_over.refused)
    for bus in (hand_over, recording):
        bus.shutdown()


def test_realtime_publisher_sends_python_can_messages_to_it(codec):
    bus = HandOverBus("test")
    publisher = Publisher(bus, realtime=True, codec=codec, epoch_ns=0)
    values = {s.name: s.offset for s in codec["RadarSpeed"].signals if s.name != "Counter"}
    publisher.send("RadarSpeed", values, 0)
    batch = bus.take()
    assert batch.t_ns.tolist() == [0] and batch.arbitration_id.tolist() == [0x110]
    assert bytes(batch.data[0]) == codec.encode("RadarSpeed", values | {"Counter": 0})
    bus.shutdown()


def test_hand_built_messages_keep_their_flags_and_short_data_is_zero_padded():
    bus = HandOverBus("test")
    messages = [
        can.Message(timestamp=1.5, arbitration_id=0x1ABCDEF, is_extended_id=True, data=b"\x01\x02\x03"),
        can.Message(timestamp=2.0, arbitration_id=0x7FF, is_extended_id=False, is_remote_frame=True, dlc=2),
        can.Message(timestamp=2.25, arbitration_id=0x100, is_extended_id=False, data=bytes(range(8))),
    ]
    for message in messages:
        bus.send(message)
    bus.frames.add_row((2.5, 0x101, False, False, False, 4, 0x04030201))
    batch = bus.take()
    assert batch.t_ns.tolist() == [1_500_000_000, 2_000_000_000, 2_250_000_000, 2_500_000_000]
    assert batch.arbitration_id.tolist() == [0x1ABCDEF, 0x7FF, 0x100, 0x101]
    assert batch.is_extended.tolist() == [True, False, False, False]
    assert batch.is_remote.tolist() == [False, True, False, False]
    assert batch.dlc.tolist() == [3, 2, 8, 4]
    assert batch.data.tolist() == [
        [1, 2, 3, 0, 0, 0, 0, 0],
        [0] * 8,
        list(range(8)),
        [1, 2, 3, 4, 0, 0, 0, 0],
    ]
    _assert_same(frames_from_messages(messages), batch.slice(0, 3))
    bus.shutdown()
