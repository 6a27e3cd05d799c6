"""Truncated, corrupted and crashed recordings, and a full disk."""

from __future__ import annotations

import errno
import io
import os
import signal
import struct
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader

from daq.mcapio import Recorder, RecordingError, RecordingReader
from daq.records import FrameBatch

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture
def recording(tmp_path, batches) -> tuple[bytes, list]:
    """A 3-chunk recording (0.2 s chunks) and its chunk indexes from the mcap library."""
    path = tmp_path / "whole.mcap"
    with Recorder(path, flush_interval_s=0.2) as recorder:
        recorder.write_frames(batches.bus_frames(600, period_ns=1_000_000))
    data = path.read_bytes()
    with open(path, "rb") as f:
        chunks = make_reader(f).get_summary().chunk_indexes
    assert len(chunks) == 3
    return data, chunks


def _read_all(data: bytes) -> tuple[int, object]:
    with RecordingReader(io.BytesIO(data)) as reader:
        frames = sum(len(b) for b in reader.iter_frames())
        return frames, reader.report


def test_truncation_at_any_offset_reads_every_complete_chunk(recording):
    data, chunks = recording
    cuts = sorted(
        {
            *range(9, len(data), max(1, len(data) // 150)),
            *(c.chunk_start_offset + c.chunk_length for c in chunks),
        }
    )
    for cut in cuts:
        frames, report = _read_all(data[:cut])
        complete_before = sum(200 for c in chunks if c.chunk_start_offset + c.chunk_length <= cut)
        assert frames == complete_before, cut
        assert not report.complete and report.reason, cut
        if frames:
            assert report.last_good_t_ns == (frames - 1) * 1_000_000


def test_bit_flip_in_a_chunk_loses_that_chunk_only(recording):
    data, chunks = recording
    middle = chunks[1]
    damaged = bytearray(data)
    damaged[middle.chunk_start_offset + middle.chunk_length - 20] ^= 0xFF
    frames, report = _read_all(bytes(damaged))
    assert frames == 400
    assert (report.complete, report.chunks_read, report.chunks_damaged) == (False, 2, 1)
    assert report.damage[0][:2] == (middle.chunk_start_offset, middle.chunk_length)


def test_huge_length_field_is_damage_not_an_allocation(recording):
    data, chunks = recording
    damaged = bytearray(data)
    struct.pack_into("<Q", damaged, chunks[1].chunk_start_offset + 1, 2**62)
    frames, report = _read_all(bytes(damaged))
    assert frames == 400  # the summary's chunk index skips to the third chunk
    assert not report.complete and "runs past" in report.reason


def test_not_an_mcap_file_is_a_recording_error():
    with pytest.raises(RecordingError, match="not an MCAP file"):
        RecordingReader(io.BytesIO(b"hello, world, this is not MCAP"))


class _DiskFull(io.BytesIO):
    """A file that refuses writes once it holds ``capacity`` bytes."""

    def __init__(self, capacity: int) -> None:
        super().__init__()
        self.capacity = capacity

    def write(self, data) -> int:
        if self.tell() + len(data) > self.capacity:
            super().write(bytes(data)[: self.capacity - self.tell()])
            raise OSError(errno.ENOSPC, "No space left on device")
        return super().write(data)


def test_full_disk_raises_recording_error_and_leaves_a_readable_file(batches):
    frames = batches.bus_frames(20_000, period_ns=1_000_000)
    target = _DiskFull(capacity=60_000)
    recorder = Recorder(target, flush_interval_s=0.1)
    with pytest.raises(RecordingError, match="disk full") as caught:
        for start in range(0, len(frames), 500):
            recorder.write_frames(FrameBatch(**{k: v[start : start + 500] for k, v in vars(frames).items()}))
    assert "readable up to byte" in str(caught.value)
    recorder.close()  # after the failure: closes without raising again
    frames, report = _read_all(target.getvalue())
    assert frames > 0 and frames % 100 == 0  # whole 0.1 s chunks only
    assert report.chunks_damaged == 0 and not report.complete


@pytest.mark.slow
def test_kill_minus_nine_loses_at_most_one_flush_interval(tmp_path):
    path = tmp_path / "crash.mcap"
    script = textwrap.dedent(
        f"""
        import sys, time
        import numpy as np
        from daq.mcapio import Recorder
        from daq.records import FrameBatch
        with Recorder({str(path)!r}, flush_interval_s=0.5, clock=time.monotonic_ns) as recorder:
            for i in range(10**6):
                t = np.array([time.time_ns()], np.int64)
                one = np.zeros(1, bool)
                recorder.write_frames(FrameBatch(t, np.array([0x100], np.uint32), one, one, one,
                                                 np.array([8], np.uint8), np.zeros((1, 8), np.uint8)))
                if i == 0:
                    print("started", flush=True)
                time.sleep(0.001)
        """
    )
    child = subprocess.Popen([sys.executable, "-c", script], cwd=ROOT, stdout=subprocess.PIPE, text=True)
    assert child.stdout.readline().strip() == "started"
    time.sleep(2.2)
    killed_at = time.time_ns()
    os.kill(child.pid, signal.SIGKILL)
    child.wait(timeout=10)
    with RecordingReader(path) as reader:
        t_ns = np.concatenate([b.t_ns for b in reader.iter_frames()])
        assert not reader.report.complete
    assert t_ns.size > 0
    lost_s = (killed_at - int(t_ns.max())) / 1e9
    assert lost_s < 0.5 + 0.3, f"lost {lost_s:.2f} s of frames"
