"""The recorder writes the decoded messages the pipeline decoded: one decode per frame, same records.

A recording's frames, with some made unreadable (wrong DLC, unknown ID) so that the decoded rows
skip frames, go through the pipeline in different batchings into the MCAP sink: aligned, the files
are identical; aligned or live, their ``/decoded/*`` channels equal one decode of all the frames.
"""

from __future__ import annotations

import errno
import io
import itertools
from pathlib import Path

import cantools
import numpy as np
import pytest
from mcap.reader import make_reader

from bridge.batch_decode import BatchDecoder
from daq.analyze import recorded_setup
from daq.cli._sinks import DBC_FILE
from daq.comparison import ModelComparison
from daq.mcapio import Recorder, RecordingReader
from daq.mcapio.dbc_channels import decoded_types
from daq.mcapio.writer import LANES
from daq.pipeline import Pipeline, Sink
from daq.records import BusStatistics, FrameBatch, WindowBatch
from daq.sinks import RecorderSink
from model.identify import IDENTIFIED, TractionFit

SOURCE = Path(__file__).parents[2] / "recordings" / "26kn-15pct-12kmh.mcap"
FRAMES = 30_000


@pytest.fixture(scope="module")
def source() -> tuple[FrameBatch, object, object]:
    with RecordingReader(SOURCE) as reader:
        calibration, site = recorded_setup(reader)
        frames = FrameBatch.concat(list(reader.iter_frames()))
    frames = frames.slice(0, FRAMES)
    dlc, ids = frames.dlc.copy(), frames.arbitration_id.copy()
    dlc[100::997] = 3  # wrong DLC
    ids[200::1499] = 0x7FF  # unknown ID
    damaged = FrameBatch(**{**vars(frames), "dlc": dlc, "arbitration_id": ids})
    return damaged, calibration, site


def _record(path: Path, source, batch: int, aligned: bool = True, gather_s: float = 0.0) -> bytes:
    """``source`` through the pipeline into ``path`` in batches of ``batch`` frames; gathering, a
    clock that advances 40 ms a call."""
    frames, calibration, site = source
    recorder = Recorder(path, dbc_path=DBC_FILE, clock=lambda: 0)
    ticks = itertools.count(0, 40_000_000)
    sink = RecorderSink(recorder, aligned=aligned, gather_s=gather_s, clock=lambda: next(ticks))
    pipeline = Pipeline(calibration, ModelComparison(site), [sink])
    for start in range(0, len(frames), batch):
        pipeline.process(frames.slice(start, min(start + batch, len(frames))))
    pipeline.finish(str(path))
    return path.read_bytes()


def test_batching_does_not_change_the_file(tmp_path, source):
    assert _record(tmp_path / "a.mcap", source, 333) == _record(tmp_path / "b.mcap", source, 4096)


@pytest.mark.parametrize(
    ("aligned", "gather_s"), [(True, 0.0), (False, 0.0), (False, 0.1)], ids=["aligned", "live", "gathered"]
)
def test_decoded_channels_equal_one_decode_of_all_frames(tmp_path, source, aligned, gather_s):
    frames = source[0]
    path = tmp_path / "rec.mcap"
    _record(path, source, 777, aligned, gather_s)
    whole = BatchDecoder().decode(frames)
    assert whole.rejected["wrong_dlc"] > 0 and whole.rejected["unknown_id"] > 0
    with RecordingReader(path) as reader:
        for decoded_type in decoded_types(cantools.database.load_file(DBC_FILE)):
            want = whole.messages[decoded_type.message_name]
            got = reader.read_topic(decoded_type.topic)
            assert len(want) > 0
            np.testing.assert_array_equal(got["log_time"], want.t_ns)
            for signal, field in decoded_type.fields.items():
                np.testing.assert_array_equal(got[field], want.signals[signal], err_msg=field)


def test_the_recorder_given_decoded_messages_writes_what_it_would_decode(tmp_path, source):
    frames = source[0]
    paths = tmp_path / "own.mcap", tmp_path / "given.mcap"
    for path, messages in zip(paths, (None, BatchDecoder().decode(frames).messages), strict=True):
        with Recorder(path, dbc_path=DBC_FILE, clock=lambda: 0, chunk_size=64 << 10) as recorder:
            recorder.write_frames(frames, messages)  # small chunks: many pieces of the batch
    assert paths[0].read_bytes() == paths[1].read_bytes()


def test_aligned_chunks_hold_at_most_one_half_second_of_frame_time(tmp_path, source):
    """Each half second of frame time is written out as chunks of its own (a kill loses about one)."""
    path = tmp_path / "rec.mcap"
    _record(path, source, 2048)
    with path.open("rb") as f:
        chunks = make_reader(f).get_summary().chunk_indexes
    period = RecorderSink(None, aligned=True).period_ns  # type: ignore[arg-type]
    assert period == 500_000_000 and len(chunks) > 3 * len(LANES)
    for chunk in chunks:  # windows are stamped at their end: 0.1 ... 0.5 s is the first half second's
        assert chunk.message_end_time - chunk.message_start_time <= period, chunk


class _FillingDisk(io.BytesIO):
    """A file that refuses every write once ``full`` is set (ENOSPC)."""

    full = False

    def write(self, data) -> int:
        if self.full:
            raise OSError(errno.ENOSPC, "No space left on device")
        return super().write(data)


def test_a_live_recording_that_failed_takes_refits_without_raising(source):
    """After a full disk the live logger goes on (a refit lands later, and must not stop it)."""
    frames = source[0].slice(0, 5_000)
    disk = _FillingDisk()
    sink = RecorderSink(Recorder(disk, clock=lambda: 0, chunk_size=1024), aligned=False)
    disk.full = True
    sink.write_frames(frames, BatchDecoder().decode(frames))  # small chunks: the first one fails
    assert sink.failure is not None and "disk full" in str(sink.failure)
    fit = TractionFit(
        True, dict.fromkeys(IDENTIFIED, 1.0), dict.fromkeys(IDENTIFIED, (1.0, 1.0)), 20, 9.0, 1.0, 1.0, 1.0
    )
    sink.write_identification(int(frames.t_ns[-1]), fit)
    sink.close()


class CallLog(Sink):
    """Logs each call: ("windows", their ends) or ("stats", instant, frames received)."""

    def __init__(self, interleaved: bool) -> None:
        self.interleaved = interleaved
        self.calls: list[tuple] = []

    def write_windows(self, windows: WindowBatch) -> None:
        self.calls.append(("windows", windows.t_ns.tolist()))

    def write_bus_stats(self, t_ns: int, stats: BusStatistics) -> None:
        self.calls.append(("stats", t_ns, stats.received))


def test_a_sink_that_indexes_by_time_takes_a_batch_of_windows_in_one_call(source):
    """Both sinks get the same windows and snapshots; the interleaved one split at each snapshot
    (a whole second of frame time), the other in one call per batch, its snapshots after."""
    frames, calibration, site = source
    ordered, by_time = CallLog(interleaved=True), CallLog(interleaved=False)
    pipeline = Pipeline(calibration, ModelComparison(site), [ordered, by_time])
    batch = pipeline.process(frames)
    assert batch is not None and len(batch) > 20
    snapshots = [call for call in ordered.calls if call[0] == "stats"]
    assert len(snapshots) >= 2 and all(t % 1_000_000_000 == 0 for _, t, _ in snapshots)
    assert by_time.calls == [("windows", batch.t_ns.tolist()), *snapshots]
    parts = [call[1] for call in ordered.calls if call[0] == "windows"]
    assert len(parts) == len(snapshots) + 1 and [t for part in parts for t in part] == batch.t_ns.tolist()
    for k, (_, t_ns, _) in enumerate(snapshots):  # each snapshot right after the window ending on it
        assert ordered.calls[2 * k + 1] == snapshots[k] and parts[k][-1] == t_ns


def _messages_by_topic(path: Path) -> dict[str, list[tuple[int, bytes]]]:
    """Per topic, its messages as (log time, data), in time order (a topic's verdict strings each
    have a channel of their own: their file order depends on the batches)."""
    with path.open("rb") as f:
        found: dict[str, list[tuple[int, bytes]]] = {}
        for _, channel, message in make_reader(f).iter_messages(log_time_order=False):
            found.setdefault(channel.topic, []).append((message.log_time, message.data))
    return {topic: sorted(messages) for topic, messages in found.items()}


def test_a_gathered_live_recording_holds_the_messages_of_a_straight_one(tmp_path, source):
    """Gathering changes when the recorder is called, not what it records: every topic's messages."""
    straight = _messages_by_topic(_written(tmp_path / "straight.mcap", source, 0.0))
    gathered = _messages_by_topic(_written(tmp_path / "gathered.mcap", source, 0.1))
    assert {"/derived/TractiveState", "/derived/BusStats", "/derived/Identification"} <= set(straight)
    assert gathered == straight


def _written(path: Path, source, gather_s: float) -> Path:
    _record(path, source, 250, aligned=False, gather_s=gather_s)
    return path


class CallingRecorder:
    """A stand-in for the Recorder: the calls it gets, as (method, rows or instant)."""

    def __init__(self) -> None:
        self.calls: list[tuple[str, object]] = []

    def write_frames(self, frames: FrameBatch, messages: object) -> None:
        self.calls.append(("frames", len(frames)))

    def write_windows(self, windows: WindowBatch) -> None:
        self.calls.append(("windows", len(windows)))

    def write_bus_statistics(self, t_ns: int, stats: BusStatistics) -> None:
        self.calls.append(("stats", t_ns))

    def write_identification(self, t_ns: int, fit: TractionFit) -> None:
        self.calls.append(("fit", t_ns))

    def poll(self) -> None:
        self.calls.append(("poll", None))

    def close(self) -> None:
        self.calls.append(("close", None))


def test_gathering_hands_over_once_its_time_has_passed_when_quiet_and_at_close(source):
    frames, calibration, site = source
    windows = Pipeline(calibration, ModelComparison(site)).process(frames.slice(0, 20_000))
    assert windows is not None and len(windows) >= 5
    decoder = BatchDecoder()

    def frames_in(start: int, stop: int) -> tuple[FrameBatch, object]:
        part = frames.slice(start, stop)
        return part, decoder.decode(part)

    now = [0]
    recorder = CallingRecorder()
    sink = RecorderSink(recorder, gather_s=0.1, clock=lambda: now[0])  # type: ignore[arg-type]
    sink.write_frames(*frames_in(0, 100))
    sink.write_windows(windows.slice(0, 2))
    now[0] = 99_999_999
    sink.write_frames(*frames_in(100, 200))
    sink.write_bus_stats(5, BusStatistics())
    assert recorder.calls == []  # less than 0.1 s since the first
    now[0] = 100_000_000
    sink.write_windows(windows.slice(2, 5))
    assert recorder.calls == [("frames", 200), ("windows", 5), ("stats", 5)]
    recorder.calls.clear()
    sink.write_frames(*frames_in(200, 300))
    sink.poll()  # the bus is quiet: all of it now
    assert recorder.calls == [("frames", 100), ("poll", None)]
    recorder.calls.clear()
    sink.write_frames(*frames_in(300, 400))
    sink.close()
    assert recorder.calls == [("frames", 100), ("close", None)]
