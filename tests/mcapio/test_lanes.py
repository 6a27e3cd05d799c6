"""Raw, decoded and derived channels in chunks of their own, and readers that skip the others' chunks."""

from __future__ import annotations

import io

import numpy as np
import pytest
from mcap.reader import make_reader

from daq.mcapio import Recorder, RecordingReader
from daq.mcapio.writer import LANES
from daq.records import WindowBatch

SECOND = 1_000_000_000


def _slice(batch, start: int, stop: int):
    return type(batch)(**{k: v[start:stop] for k, v in vars(batch).items()})


@pytest.fixture
def recording(tmp_path, batches, dbc_path):
    """3 s of frames (1.22 kHz) with their windows (10 Hz), written second by second as live."""
    frames = batches.bus_frames(3660, period_ns=819_672)
    windows = batches.windows(30)
    path = tmp_path / "lanes.mcap"
    with Recorder(path, dbc_path=dbc_path, flush_interval_s=0.5) as recorder:
        for second in range(3):
            f0, f1 = np.searchsorted(frames.t_ns, [second * SECOND, (second + 1) * SECOND])
            recorder.write_frames(_slice(frames, f0, f1))
            recorder.write_windows(_slice(windows, second * 10, second * 10 + 10))
    return path, frames, windows


def _lane(topic: str) -> str:
    return next(prefix for prefix in LANES if topic.startswith(prefix))


def test_every_chunk_holds_channels_of_one_kind_only(recording):
    path, _, _ = recording
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    kinds = [
        {_lane(summary.channels[c].topic) for c in chunk.message_index_offsets}
        for chunk in summary.chunk_indexes
    ]
    assert all(len(k) == 1 for k in kinds)
    assert set().union(*kinds) == set(LANES)
    for chunk in summary.chunk_indexes:  # each lane keeps the flush interval
        assert chunk.message_end_time - chunk.message_start_time < SECOND // 2


def test_frames_and_windows_read_back_skipping_the_other_chunks(recording):
    path, frames, windows = recording
    with RecordingReader(path) as reader:
        got = list(reader.iter_frames())
        frames_report = reader.report
        got_windows = list(reader.iter_windows())
        windows_report = reader.report
    np.testing.assert_array_equal(np.concatenate([b.t_ns for b in got]), frames.t_ns)
    np.testing.assert_array_equal(np.concatenate([b.data for b in got]), frames.data)
    np.testing.assert_array_equal(np.concatenate([w.t_ns for w in got_windows]), windows.t_ns)
    for name in WindowBatch.column_names():
        np.testing.assert_array_equal(
            np.concatenate([getattr(w, name) for w in got_windows]), getattr(windows, name), err_msg=name
        )
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    lanes = [
        _lane(summary.channels[next(iter(c.message_index_offsets))].topic) for c in summary.chunk_indexes
    ]
    assert frames_report.complete and windows_report.complete
    assert (frames_report.chunks_read, frames_report.chunks_skipped) == (
        lanes.count("/can/"),
        len(lanes) - lanes.count("/can/"),
    )
    assert (windows_report.chunks_read, windows_report.chunks_skipped) == (
        lanes.count("/derived/"),
        len(lanes) - lanes.count("/derived/"),
    )


def test_other_readers_see_every_message_in_time_order(recording):
    path, frames, windows = recording
    with open(path, "rb") as f:
        times = [m.log_time for _, _, m in make_reader(f).iter_messages(log_time_order=True)]
    decoded = len(frames)  # bus_frames holds only the DBC's messages with their DLC
    assert len(times) == len(frames) + decoded + 3 * len(windows)
    assert times == sorted(times)


def test_a_damaged_decoded_chunk_is_skipped_by_frames_and_seen_by_a_full_pass(recording):
    path, frames, _ = recording
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    decoded = next(
        c
        for c in summary.chunk_indexes
        if all(summary.channels[i].topic.startswith("/decoded/") for i in c.message_index_offsets)
    )
    data = bytearray(path.read_bytes())
    data[decoded.chunk_start_offset + decoded.chunk_length - 20] ^= 0xFF
    with RecordingReader(io.BytesIO(bytes(data))) as reader:
        assert sum(len(b) for b in reader.iter_frames()) == len(frames)
        assert reader.report.complete and reader.report.chunks_damaged == 0
    with RecordingReader(io.BytesIO(bytes(data))) as reader:
        report = reader.report  # a pass for nothing in particular checks every chunk
        assert (report.complete, report.chunks_damaged, report.chunks_skipped) == (False, 1, 0)


def test_without_summary_nothing_is_skipped(recording):
    path, _, _ = recording
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    last = max(summary.chunk_indexes, key=lambda c: c.chunk_start_offset)
    cut = path.read_bytes()[: last.chunk_start_offset + last.chunk_length]  # data section only
    with RecordingReader(io.BytesIO(cut)) as reader:
        frames = sum(len(b) for b in reader.iter_frames())
        report = reader.report
    assert frames > 0 and report.chunks_skipped == 0 and not report.complete


def test_small_chunks_close_each_lane_mid_batch(tmp_path, batches, dbc_path):
    """A tiny chunk_size closes chunks of both lanes inside a batch; every frame comes back once."""
    frames = batches.bus_frames(5000)
    path = tmp_path / "small-chunks.mcap"
    with Recorder(path, dbc_path=dbc_path, chunk_size=4096) as recorder:
        for start in range(0, len(frames), 777):
            recorder.write_frames(_slice(frames, start, start + 777))
    with RecordingReader(path) as reader:
        got = np.concatenate([b.t_ns for b in reader.iter_frames()])
    np.testing.assert_array_equal(got, frames.t_ns)
    with open(path, "rb") as f:
        for chunk in make_reader(f).get_summary().chunk_indexes:
            assert chunk.uncompressed_size <= 4096
