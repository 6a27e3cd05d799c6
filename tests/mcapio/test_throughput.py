"""Write and read throughput on 1 M frames (numbers printed; run with -s to see them)."""

from __future__ import annotations

import time

import numpy as np
import pytest

from daq.mcapio import Recorder, RecordingReader
from daq.records import FrameBatch

N = 1_000_000


@pytest.mark.slow
@pytest.mark.parametrize("with_dbc", [False, True], ids=["raw", "raw+decoded"])
def test_throughput_on_a_million_frames(tmp_path, batches, dbc_path, with_dbc):
    frames = batches.bus_frames(N)
    path = tmp_path / "million.mcap"
    start = time.perf_counter()
    with Recorder(path, dbc_path=dbc_path if with_dbc else None) as recorder:
        for first in range(0, N, 4096):
            recorder.write_frames(FrameBatch(**{k: v[first : first + 4096] for k, v in vars(frames).items()}))
    write_s = time.perf_counter() - start
    start = time.perf_counter()
    with RecordingReader(path) as reader:
        t_ns = np.concatenate([b.t_ns for b in reader.iter_frames()])
    read_s = time.perf_counter() - start
    kind = "with" if with_dbc else "without"
    print(
        f"\n{N} frames ({kind} decoded channels): write {N / write_s / 1e6:.2f} M/s, "
        f"read {N / read_s / 1e6:.2f} M/s, {path.stat().st_size / 1e6:.1f} MB"
    )
    np.testing.assert_array_equal(t_ns, frames.t_ns)
    assert N / read_s > 0.5e6 and N / write_s > 0.3e6  # loose floor on a shared 2-core machine
