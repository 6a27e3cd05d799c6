"""Inputs of a replay: other writers' MCAP, python-can logs (ASC, BLF, candump), damaged files."""

from __future__ import annotations

import can
import pytest

from daq.mcapio import RecordingError
from daq.replay import LogFrames, RecordingFrames, open_frames, replay
from model.errors import ParameterError


def _frames_by_format(batch, build) -> list[can.Message]:
    # error frames carry no ID or data in every format; checked separately
    return [m for m in build.as_messages(batch, channel=0) if not m.is_error_frame]


@pytest.mark.parametrize(
    ("suffix", "remote_dlc"),
    [(".asc", True), (".blf", True), (".log", False), (".csv", True)],  # python-can's .log writer drops it
)
def test_python_can_logs_replay_like_the_recording(tmp_path, build, collector, suffix, remote_dlc):
    batch = build.concat(build.rig_like(0.03), build.odd_frames(build.T0_NS + 40_000_000))
    written = _frames_by_format(batch, build)
    path = tmp_path / f"run{suffix}"
    with can.Logger(path) as writer:
        for message in written:
            writer.on_message_received(message)
    source = open_frames(path)
    assert isinstance(source, LogFrames)
    bus = collector()
    stats = replay(source, bus.sender, realtime=False)
    received = bus.drain()
    assert stats.sent == len(written) and source.lost == ""
    assert [(m.arbitration_id, m.is_extended_id, m.is_remote_frame) for m in received] == [
        (m.arbitration_id, m.is_extended_id, m.is_remote_frame) for m in written
    ]
    assert [m.dlc for m in received if remote_dlc or not m.is_remote_frame] == [
        m.dlc for m in written if remote_dlc or not m.is_remote_frame
    ]
    assert [bytes(m.data) for m in received if not m.is_remote_frame] == [
        bytes(m.data) for m in written if not m.is_remote_frame
    ]
    # ASC and candump store time relative to a start or in us; compare relative times
    for got, want in zip(received, written, strict=True):
        assert got.timestamp - received[0].timestamp == pytest.approx(
            want.timestamp - written[0].timestamp, abs=1e-6
        )


def test_hand_written_candump_log(build, collector):
    """tests/fixtures/candump_short.log: ``candump -l`` lines of two interfaces."""
    source = open_frames(build.FIXTURES / "candump_short.log")
    bus = collector(preserve_timestamps=False)
    stats = replay(source, bus.sender)
    received = bus.drain()
    assert [m.arbitration_id for m in received] == [0x100, 0x110, 0x100, 0x1ABCDEF0, 0x120, 0x7FF, 0x131]
    assert bytes(received[1].data) == bytes(range(1, 9)) and received[3].is_extended_id
    assert received[4].is_remote_frame and received[4].dlc == 4 and received[5].dlc == 0
    assert 0.0085 < received[-1].timestamp - received[0].timestamp < 0.05  # paced: 9 ms recorded
    assert stats.lateness.count == 7
    only_vcan1 = LogFrames(build.FIXTURES / "candump_short.log", channels=["vcan1"])
    assert [m.arbitration_id for m in only_vcan1] == [0x1ABCDEF0, 0x131]


def test_foreign_mcap_with_two_topics_merges_them_in_time(tmp_path, build):
    written = build.write_two_topics(tmp_path / "two.mcap", 50)
    source = open_frames(tmp_path / "two.mcap")
    assert isinstance(source, RecordingFrames) and source.topics == ["/can/a", "/can/b"]
    frames = list(source)
    assert [(m.channel, m.timestamp, m.arbitration_id) for m in frames] == [
        (topic, t / 10**9, can_id) for topic, t, can_id in written
    ]
    assert [m.arbitration_id for m in open_frames(tmp_path / "two.mcap", ["/can/b"])] == [0x201] * 25


def test_unknown_topic_lists_the_topics_of_the_file(tmp_path, build):
    build.write_two_topics(tmp_path / "two.mcap", 4)
    with pytest.raises(ParameterError, match=r"--topic '/can/c' .* /can/a, /can/b"):
        open_frames(tmp_path / "two.mcap", ["/can/c"])


def test_truncated_recording_replays_what_is_readable(tmp_path, build, collector):
    batch = build.rig_like(3.0)
    path = build.write_recording(tmp_path / "run.mcap", batch, flush_interval_s=0.5)
    data = path.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: int(len(data) * 0.6)])
    source = open_frames(cut)
    bus = collector()
    stats = replay(source, bus.sender, realtime=False)
    received = bus.drain()
    assert 0 < stats.sent < len(batch)
    assert build.as_tuples(received) == build.expected(batch)[: stats.sent]  # a prefix, in order
    assert "damaged recording" in source.lost and "bytes unreadable" in source.lost


def test_recording_damaged_in_the_middle_skips_the_chunk(tmp_path, build):
    batch = build.rig_like(3.0)
    path = build.write_recording(tmp_path / "run.mcap", batch, flush_interval_s=0.5)
    data = bytearray(path.read_bytes())
    middle = len(data) // 2
    data[middle : middle + 64] = bytes(64)
    path.write_bytes(bytes(data))
    source = open_frames(path)
    frames = list(source)
    assert 0 < len(frames) < len(batch) and "damaged" in source.lost
    times = [m.timestamp for m in frames]
    assert times == sorted(times) and times[-1] == batch.t_ns[-1] / 10**9  # resumed after the damage


def test_mcap_without_can_frames_is_refused(tmp_path, build):
    from daq.mcapio import Recorder

    with Recorder(tmp_path / "empty.mcap"):
        pass
    with pytest.raises(RecordingError, match="no can_msgs/msg/Frame channel"):
        open_frames(tmp_path / "empty.mcap")


def test_not_an_mcap_file_is_refused(tmp_path):
    (tmp_path / "x.mcap").write_bytes(b"hello, not a recording\n")
    with pytest.raises(RecordingError, match="not an MCAP file"):
        open_frames(tmp_path / "x.mcap")
    (tmp_path / "x.bin").write_bytes(b"\x00" * 10)
    with pytest.raises(ParameterError, match=r"x\.bin is neither an MCAP recording nor a python-can log"):
        open_frames(tmp_path / "x.bin")


def test_damaged_log_reports_where_it_stopped(tmp_path, build):
    lines = (build.FIXTURES / "candump_short.log").read_text().splitlines()
    path = tmp_path / "bad.log"
    path.write_text("\n".join([*lines[:3], "(1230768000.004) vcan0 1zz#0102", *lines[3:]]) + "\n")
    source = open_frames(path)
    assert len(list(source)) == 3
    assert "unreadable after frame 3" in source.lost
