"""replay(): order, content, recorded timestamps and timing, and each option's effect."""

from __future__ import annotations

import threading
import time

import can
import numpy as np
import pytest
from stepping_clock import SteppingClock

from bridge.bus import open_bus
from bridge.errors import BusError
from daq.replay import IdFilter, ReplayStats, open_frames, parse_id_filter, replay
from daq.replay.stats import LatenessHistogram
from model.errors import ParameterError


@pytest.fixture
def two_seconds(tmp_path, build):
    batch = build.rig_like(2.0)
    return batch, open_frames(build.write_recording(tmp_path / "run.mcap", batch))


def test_max_sends_every_frame_in_order_with_its_recorded_timestamp(tmp_path, build, collector):
    batch = build.concat(build.rig_like(0.05), build.odd_frames(build.T0_NS + 60_000_000))
    source = open_frames(build.write_recording(tmp_path / "run.mcap", batch))
    bus = collector()
    stats = replay(source, bus.sender, realtime=False)
    assert build.as_tuples(bus.drain()) == build.expected(batch)
    assert (stats.sent, stats.refused, stats.skipped, stats.passes) == (len(batch), 0, 0, 1)
    assert stats.lateness.count == 0  # no deadlines without pacing


def test_1x_timing_against_the_recorded_times(two_seconds, collector):
    batch, source = two_seconds
    bus = collector(preserve_timestamps=False)  # arrivals stamped with the wall clock at send
    stats = replay(source, bus.sender)
    received = bus.drain()
    assert [m.arbitration_id for m in received] == batch.arbitration_id.tolist()
    arrival = np.array([m.timestamp for m in received])
    recorded = (batch.t_ns - batch.t_ns[0]) / 1e9
    error_us = np.abs((arrival - arrival[0]) - recorded) * 1e6
    p50, p99 = np.percentile(error_us, [50, 99])
    print(f"1x timing error vs recorded: p50 {p50:.1f} us, p99 {p99:.1f} us, max {error_us.max():.1f} us")
    print(f"lateness: {stats.as_dict()}")
    # the behaviour: every frame paced (one deadline each), none early, the whole run not early;
    # the timing figures themselves are the P5 benchmark's (bench/bench_replay.py), not asserted here
    assert stats.lateness.count == len(batch) and stats.wall_ns > 1.998e9
    assert np.all(np.diff(arrival) >= -1e-3)


def test_a_busy_bus_refuses_frames_and_a_shut_down_one_ends_the_replay(tmp_path, build):
    source = open_frames(build.write_recording(tmp_path / "run.mcap", build.rig_like(0.05)))
    sender, receiver = open_bus(channel="replay-full"), open_bus(channel="replay-full", rx_queue_size=1)
    try:
        stats = replay(source, sender, realtime=False, send_timeout_s=0)
        assert stats.sent == 1 and stats.refused == len(list(source)) - 1
    finally:
        receiver.shutdown()
    sender.shutdown()
    with pytest.raises(BusError, match=r"cannot send on VirtualBus .*: Cannot operate on a closed bus$"):
        replay(source, sender, realtime=False)


class StampingBus(can.BusABC):
    """A bus that keeps each frame's send time on ``clock`` [ns]."""

    def __init__(self, clock: SteppingClock) -> None:
        super().__init__(channel="stamping")
        self.clock = clock
        self.sent_at_ns: list[int] = []

    def send(self, msg, timeout=None):
        self.sent_at_ns.append(self.clock.now_ns)

    def _recv_internal(self, timeout):
        return None, False


@pytest.fixture
def fake_time(monkeypatch) -> tuple[SteppingClock, StampingBus]:
    """A stepping clock that ``time.sleep`` advances (deterministic pacing), and a bus stamping with it."""
    clock = SteppingClock()
    monkeypatch.setattr(time, "sleep", clock.sleep)
    bus = StampingBus(clock)
    yield clock, bus
    bus.shutdown()


def test_rate_scales_the_timing(tmp_path, build, fake_time):
    clock, bus = fake_time
    batch = build.rig_like(1.0)
    source = open_frames(build.write_recording(tmp_path / "run.mcap", batch))
    stats = replay(source, bus, rate=10, clock_ns=clock)
    arrival = np.array(bus.sent_at_ns)
    recorded = (batch.t_ns - batch.t_ns[0]) / 10
    assert np.all(np.abs(arrival - arrival[0] - recorded) < 20 * clock.step_ns)  # on time, to a few reads
    assert recorded[-1] <= stats.wall_ns < recorded[-1] + 1_000_000
    assert stats.recorded_ns == pytest.approx(batch.t_ns[-1] - batch.t_ns[0], abs=1_000)


def test_deadlines_are_absolute_so_one_late_send_delays_no_later_frame(build):
    """A fake clock: the 3rd send takes 3 ms; frames 0.5 ms apart catch up, then are on time again."""
    now = [0]

    def clock() -> int:
        now[0] += 1_000  # each reading costs 1 us
        return now[0]

    class SlowBus(can.BusABC):
        def __init__(self):
            super().__init__(channel="slow")
            self.sends = 0

        def send(self, msg, timeout=None):
            self.sends += 1
            if self.sends == 3:
                now[0] += 3_000_000

        def _recv_internal(self, timeout):
            return None, False

    frames = [can.Message(timestamp=100 + k * 0.0005, arbitration_id=k) for k in range(20)]
    late = []
    original = LatenessHistogram.add

    def record(self, late_ns):
        late.append(late_ns)
        original(self, late_ns)

    bus = SlowBus()
    LatenessHistogram.add = record
    try:
        replay(frames, bus, clock_ns=clock)
    finally:
        LatenessHistogram.add = original
        bus.shutdown()
    assert max(late[:3]) < 10_000
    assert late[3] > 2_000_000  # due at 1.5 ms, the clock reads > 3.5 ms
    assert late[3] > late[4] > late[5]  # catching up, never sleeping
    assert max(late[10:]) < 10_000  # on time again: nothing accumulated


def test_loop_repeats_the_file_and_zero_loops_until_stopped(tmp_path, build, collector):
    batch = build.rig_like(0.02)
    source = open_frames(build.write_recording(tmp_path / "run.mcap", batch))
    bus = collector()
    stats = replay(source, bus.sender, realtime=False, loops=3)
    ids = [m.arbitration_id for m in bus.drain()]
    assert ids == batch.arbitration_id.tolist() * 3 and stats.passes == 3
    stop = threading.Event()
    sent = []

    def progress(n: int) -> None:
        sent.append(n)
        if len(sent) == 5 * len(batch) + 7:
            stop.set()

    stats = replay(source, bus.sender, realtime=False, loops=0, stop=stop, progress=progress)
    assert stats.interrupted and stats.sent == 5 * len(batch) + 7 and stats.passes == 6


def test_paced_loop_starts_the_next_pass_where_the_last_one_ended(tmp_path, build, fake_time):
    clock, bus = fake_time
    batch = build.rig_like(0.5)
    source = open_frames(build.write_recording(tmp_path / "run.mcap", batch))
    replay(source, bus, rate=5, loops=2, clock_ns=clock)
    arrival = np.array(bus.sent_at_ns)
    assert arrival.size == 2 * len(batch)
    span = (batch.t_ns[-1] - batch.t_ns[0]) / 5
    slack = 20 * clock.step_ns  # a few reads of the clock
    assert abs(arrival[len(batch)] - arrival[0] - span) < slack
    assert abs(arrival[-1] - arrival[0] - 2 * span) < slack


def test_start_and_end_select_recorded_time_from_the_first_frame(tmp_path, build, collector):
    batch = build.rig_like(0.1)
    source = open_frames(build.write_recording(tmp_path / "run.mcap", batch))
    bus = collector()
    stats = replay(source, bus.sender, realtime=False, start_s=0.02, end_s=0.05)
    offsets = [round(m.timestamp * 1e9) - build.T0_NS for m in bus.drain()]
    inside = (batch.t_ns - build.T0_NS >= 20_000_000) & (batch.t_ns - build.T0_NS <= 50_000_000)
    assert len(offsets) == int(inside.sum()) == stats.sent
    assert abs(offsets[0] - 20_000_000) < 1_000 and abs(offsets[-1] - 50_000_000) < 1_000


def test_start_begins_playing_at_once(tmp_path, build, fake_time):
    clock, bus = fake_time
    source = open_frames(build.write_recording(tmp_path / "run.mcap", build.rig_like(1.0)))
    stats = replay(source, bus, start_s=0.8, clock_ns=clock)
    assert stats.wall_ns < 0.21e9 and stats.skipped > 0  # 0.2 s to play; waiting for 0.8 s would not


def test_filters_by_id_and_mask(tmp_path, build, collector):
    batch = build.concat(build.rig_like(0.05), build.odd_frames(build.T0_NS + 60_000_000))
    source = open_frames(build.write_recording(tmp_path / "run.mcap", batch))
    bus = collector()
    stats = replay(source, bus.sender, realtime=False, id_filters=[parse_id_filter("0x110")])
    assert {m.arbitration_id for m in bus.drain()} == {0x110}
    assert stats.skipped == len(batch) - stats.sent
    replay(source, bus.sender, realtime=False, id_filters=[IdFilter(0x100, 0x7E0), IdFilter(0x7FF)])
    assert {m.arbitration_id for m in bus.drain()} == {0x100, 0x110, 0x7FF}


def test_error_frames_can_be_left_out(tmp_path, build, collector):
    source = open_frames(build.write_recording(tmp_path / "odd.mcap", build.odd_frames()))
    bus = collector()
    stats = replay(source, bus.sender, realtime=False, error_frames=False)
    assert [m.is_error_frame for m in bus.drain()] == [False, False, False] and stats.skipped == 1


def test_skip_gaps_shortens_silences_only(tmp_path, build, collector):
    batch = build.concat(build.rig_like(0.1), build.rig_like(0.1, build.T0_NS + 3_000_000_000))
    source = open_frames(build.write_recording(tmp_path / "gap.mcap", batch))
    bus = collector(preserve_timestamps=False)
    stats = replay(source, bus.sender, skip_gaps_s=0.05)
    arrival = np.array([m.timestamp for m in bus.drain()])
    first_part = int((batch.t_ns < build.T0_NS + 1_000_000_000).sum())
    # never early (absolute deadlines); upper bounds loose for the shared machine, well below 2.9 s
    assert arrival[first_part] - arrival[first_part - 1] < 1.5
    assert 0.247 < arrival[-1] - arrival[0] < 2.0
    assert stats.recorded_ns == pytest.approx(3_099_000_000, abs=1_000)  # the silence still counts


def test_routes_send_each_topic_to_its_bus_in_time_order(tmp_path, build, collector):
    written = build.write_two_topics(tmp_path / "two.mcap", 40)
    a, b = collector(), collector()
    stats = replay(
        open_frames(tmp_path / "two.mcap"),
        None,
        realtime=False,
        routes={"/can/a": a.sender, "/can/b": b.sender},
    )
    got_a, got_b = a.drain(), b.drain()
    assert [m.timestamp for m in got_a] == [t / 10**9 for topic, t, _ in written if topic == "/can/a"]
    assert [m.arbitration_id for m in got_b] == [i for topic, _, i in written if topic == "/can/b"]
    assert stats.sent == 40


def test_frames_of_unrouted_channels_are_skipped_without_a_default_bus(tmp_path, build, collector):
    build.write_two_topics(tmp_path / "two.mcap", 10)
    a = collector()
    stats = replay(open_frames(tmp_path / "two.mcap"), None, realtime=False, routes={"/can/a": a.sender})
    assert (stats.sent, stats.skipped, len(a.drain())) == (5, 5, 5)


@pytest.mark.parametrize(
    ("options", "named"),
    [
        ({"rate": 0}, "--rate = 0"),
        ({"rate": float("inf")}, "--rate = inf"),
        ({"loops": -1}, "--loop = -1"),
        ({"start_s": -0.5}, "--start = -0.5"),
        ({"start_s": 2.0, "end_s": 1.0}, "--end = 1.0"),
        ({"skip_gaps_s": 0.0}, "--skip-gaps = 0.0"),
    ],
)
def test_bad_options_raise_before_anything_is_sent(options, named):
    sent = []
    with pytest.raises(ParameterError, match=named.replace("+", r"\+")):
        replay(iter([can.Message(timestamp=1.0)]), None, progress=sent.append, **options)
    assert sent == []


@pytest.mark.parametrize("text", ["xyz", "0x100:0x7FF:1", "-5", "0x100:", "0x20000000"])
def test_bad_filters_name_the_input(text):
    with pytest.raises(ParameterError, match="--filter"):
        parse_id_filter(text)


def test_filter_parsing_hex_and_decimal():
    assert parse_id_filter("0x100") == IdFilter(0x100)
    assert parse_id_filter("256:2040") == IdFilter(256, 2040)
    assert parse_id_filter("0x100:0x7F0").matches(0x10F) and not parse_id_filter("0x100:0x7F0").matches(0x110)


def test_lateness_quantiles_from_known_values():
    histogram = LatenessHistogram()
    for late_ns in [*range(1_000, 98_001, 1_000), 5_000_000, -20]:  # 1..98 us, one 5 ms, one early (0)
        histogram.add(late_ns)
    assert histogram.count == 100 and histogram.max_ns == 5_000_000
    assert histogram.quantile_ns(0.5) == pytest.approx(49_000, rel=0.021)
    assert histogram.quantile_ns(0.99) == pytest.approx(98_000, rel=0.021)
    assert histogram.quantile_ns(1.0) == 5_000_000
    assert LatenessHistogram().quantile_ns(0.5) is None
    assert ReplayStats().as_dict()["late_p99_us"] is None
