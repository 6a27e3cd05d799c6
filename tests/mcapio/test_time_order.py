"""Chunks out of place and a damaged Header record: read in time order, every frame, and said."""

from __future__ import annotations

import io
import itertools
import struct

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from mcap.reader import make_reader

from daq.mcapio import Recorder, RecordingReader

N_FRAMES, PERIOD_NS = 1200, 1_000_000  # 1.2 s of frames in 0.1 s chunks: 12 chunks


@pytest.fixture
def recording(tmp_path, batches) -> tuple[bytes, list[tuple[int, int]], np.ndarray, int]:
    """A 12-chunk recording, its chunk spans (chunk + message index records) in file order, the
    frames' times, and the offset where the data section ends (DataEnd)."""
    path = tmp_path / "whole.mcap"
    frames = batches.bus_frames(N_FRAMES, period_ns=PERIOD_NS)
    with Recorder(path, flush_interval_s=0.1) as recorder:
        recorder.write_frames(frames)
    data = path.read_bytes()
    summary = make_reader(io.BytesIO(data)).get_summary()
    spans = sorted(
        (c.chunk_start_offset, c.chunk_start_offset + c.chunk_length + c.message_index_length)
        for c in summary.chunk_indexes
    )
    assert len(spans) == 12
    return data, spans, frames.t_ns, spans[-1][1]


def _reorder(data: bytes, spans: list[tuple[int, int]], order: list[int]) -> bytes:
    """The file with its chunk spans rearranged in ``order`` (the rest of the bytes in place)."""
    first, last = spans[0][0], spans[-1][1]
    assert all(a[1] == b[0] for a, b in itertools.pairwise(spans))  # contiguous
    return data[:first] + b"".join(data[slice(*spans[i])] for i in order) + data[last:]


def _read(data: bytes) -> tuple[np.ndarray, object]:
    with RecordingReader(io.BytesIO(data)) as reader:
        t_ns = np.concatenate([b.t_ns for b in reader.iter_frames(batch_frames=500)])
        return t_ns, reader.report


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(order=st.permutations(range(12)), keep_summary=st.booleans())
def test_chunks_in_any_file_order_read_in_time_order(recording, order, keep_summary):
    data, spans, t_ns, data_end = recording
    shuffled = _reorder(data, spans, order)
    if not keep_summary:
        shuffled = shuffled[:data_end]  # as a crash leaves it: no summary to say where chunks were
    got, report = _read(shuffled)
    np.testing.assert_array_equal(got, t_ns)  # every frame, in time order, none twice
    position = {chunk: i for i, chunk in enumerate(order)}  # time rank -> place in the file
    misplaced = sum(1 for k in range(1, 12) if position[k] < max(position[j] for j in range(k)))
    assert report.chunks_out_of_order == misplaced
    assert report.frames_out_of_order == 0 and report.chunks_damaged == 0


def test_a_lying_chunk_start_time_never_delivers_frames_backwards(recording):
    data, spans, t_ns, data_end = recording
    damaged = bytearray(data[:data_end])  # no summary to correct the chunk's header
    struct.pack_into("<Q", damaged, spans[5][0] + 9, 0)  # chunk 5 claims to start at t = 0:
    got, report = _read(bytes(damaged))  # earlier than true, its frames wait and merge in place
    np.testing.assert_array_equal(got, t_ns)
    struct.pack_into("<Q", damaged, spans[5][0] + 9, int(t_ns[-1]) + 1)  # after the last frame:
    got, report = _read(bytes(damaged))  # read last, its frames would go back in time
    assert np.all(np.diff(got) > 0)
    assert report.frames_out_of_order == N_FRAMES - got.size == 100  # dropped, and counted


def test_with_a_summary_a_lying_start_time_is_corrected_by_the_messages(recording):
    data, spans, t_ns, _ = recording
    damaged = bytearray(data)
    struct.pack_into("<Q", damaged, spans[5][0] + 9, 0)
    got, report = _read(bytes(damaged))
    np.testing.assert_array_equal(got, t_ns)
    assert report.frames_out_of_order == 0


@pytest.mark.parametrize("bit", range(64))
def test_any_bit_flip_in_the_header_length_loses_no_frame(recording, bit):
    data, _, t_ns, _ = recording
    damaged = bytearray(data)
    (length,) = struct.unpack_from("<Q", damaged, 9)  # after the magic: opcode 0x01, length u64
    struct.pack_into("<Q", damaged, 9, length ^ (1 << bit))
    with RecordingReader(io.BytesIO(bytes(damaged))) as reader:
        assert reader.channels == ["/can/can0"]
        got = np.concatenate([b.t_ns for b in reader.iter_frames()])
        np.testing.assert_array_equal(got, t_ns)
        assert not reader.report.complete and "at byte" in reader.report.reason  # said, not hidden
