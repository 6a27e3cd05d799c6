"""Chunks are compressed in the recorder's own thread; the file is the same as compressing in line."""

from __future__ import annotations

import threading
import time

import numpy as np
import zstandard
from mcap.reader import make_reader

from daq.mcapio import Recorder, RecordingReader
from daq.mcapio import writer as writer_module
from daq.mcapio.writer import MAX_COMPRESSING

SECOND = 1_000_000_000
ZSTD_COMPRESSOR = zstandard.ZstdCompressor  # the real one, while the module's is replaced


def _slice(batch, start: int, stop: int):
    return type(batch)(**{k: v[start:stop] for k, v in vars(batch).items()})


class _WatchedCompressor:
    """A zstd compressor that notes the thread of each call, and can be slow (``delay_s`` a call)."""

    def __init__(self, level: int = 3, delay_s: float = 0.0, **_: object) -> None:
        self._inner = ZSTD_COMPRESSOR(level=level)
        self.delay_s = delay_s
        self.threads: list[int] = []
        self.on_call: list = []

    def compress(self, data: bytes) -> bytes:
        self.threads.append(threading.get_ident())
        for hook in self.on_call:
            hook()
        time.sleep(self.delay_s)
        return self._inner.compress(data)


def _watched(monkeypatch, delay_s: float = 0.0) -> list[_WatchedCompressor]:
    made: list[_WatchedCompressor] = []

    def make(level: int = 3, **kwargs: object) -> _WatchedCompressor:
        made.append(_WatchedCompressor(level, delay_s))
        return made[-1]

    monkeypatch.setattr(writer_module.zstandard, "ZstdCompressor", make)
    return made


def _write(path, batches, dbc_path) -> None:
    """Frames second by second, with an attachment, a metadata record and a new channel written
    while chunks closed before them may still be compressing."""
    frames = batches.bus_frames(3660, period_ns=819_672)
    windows = batches.windows(30)
    with Recorder(path, dbc_path=dbc_path, flush_interval_s=0.5) as recorder:
        for second in range(3):
            f0, f1 = np.searchsorted(frames.t_ns, [second * SECOND, (second + 1) * SECOND])
            recorder.write_frames(_slice(frames, f0, f1))
            recorder.add_attachment(f"note-{second}.txt", f"second {second}".encode(), "text/plain")
            recorder.add_metadata(f"second-{second}", {"index": str(second)})
            if second == 1:
                recorder.write_windows(_slice(windows, 0, 20))  # the derived channels appear here


def test_chunks_are_compressed_off_the_callers_thread(monkeypatch, tmp_path, batches, dbc_path):
    made = _watched(monkeypatch)
    path = tmp_path / "threaded.mcap"
    _write(path, batches, dbc_path)
    (compressor,) = made
    assert len(compressor.threads) >= 3
    assert threading.get_ident() not in compressor.threads
    with RecordingReader(path) as reader:
        assert sum(len(b) for b in reader.iter_frames()) == 3660


def test_a_slow_compression_gives_the_same_bytes(monkeypatch, tmp_path, batches, dbc_path):
    """Records written while chunks still compress land after them, at the offsets their indexes say."""
    fast = tmp_path / "fast.mcap"
    _write(fast, batches, dbc_path)
    _watched(monkeypatch, delay_s=0.05)
    slow = tmp_path / "slow.mcap"
    _write(slow, batches, dbc_path)
    assert slow.read_bytes() == fast.read_bytes()
    with open(slow, "rb") as f:
        reader = make_reader(f)
        names = [a.name for a in reader.iter_attachments()]  # read at the summary's offsets
        assert names == ["lgp30.dbc", "note-0.txt", "note-1.txt", "note-2.txt"]
        metadata = {m.name: m.metadata for m in reader.iter_metadata()}
        assert metadata["second-2"]["index"] == "2"
        assert sum(1 for _ in reader.iter_messages()) > 3660


def test_a_caller_faster_than_the_compression_waits_for_it(monkeypatch, tmp_path, batches):
    """At most MAX_COMPRESSING chunks wait for the compression (and one more being handed over)."""
    made = _watched(monkeypatch, delay_s=0.02)
    frames = batches.bus_frames(400, period_ns=SECOND // 10)  # a chunk closes every ~5 frames
    ahead = []
    written = {"calls": 0}
    path = tmp_path / "bounded.mcap"
    with Recorder(path, flush_interval_s=0.5) as recorder:
        (compressor,) = made
        compressor.on_call.append(lambda: ahead.append(written["calls"] - len(compressor.threads)))
        for start in range(0, len(frames), 5):
            recorder.write_frames(_slice(frames, start, start + 5))
            written["calls"] += 1
    assert len(compressor.threads) >= 3 * MAX_COMPRESSING
    assert max(ahead) <= MAX_COMPRESSING + 1
    with RecordingReader(path) as reader:
        assert sum(len(b) for b in reader.iter_frames()) == 400
