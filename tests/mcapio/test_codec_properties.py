"""Hypothesis: any frames round-trip; any bytes given to the reader never raise unexpectedly."""

from __future__ import annotations

import io

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from daq.mcapio import Recorder, RecordingReader
from daq.mcapio.records import MAGIC
from daq.records import FrameBatch


@st.composite
def frame_batches(draw) -> FrameBatch:
    n = draw(st.integers(1, 50))
    steps = draw(arrays(np.int64, n, elements=st.integers(0, 10**9)))
    return FrameBatch(
        t_ns=np.cumsum(steps),
        arbitration_id=draw(arrays(np.uint32, n, elements=st.integers(0, 2**29 - 1))),
        is_extended=draw(arrays(bool, n)),
        is_remote=draw(arrays(bool, n)),
        is_error=draw(arrays(bool, n)),
        dlc=draw(arrays(np.uint8, n, elements=st.integers(0, 8))),
        data=draw(arrays(np.uint8, (n, 8))),
    )


@settings(max_examples=60, deadline=None)
@given(frame_batches(), st.text(alphabet="abcdefghijklmnopqrstuvwxyz0123456789_", min_size=1, max_size=12))
def test_any_frames_round_trip(batch, channel):
    buffer = io.BytesIO()
    with Recorder(buffer, can_channel=channel, flush_interval_s=0.3) as recorder:
        recorder.write_frames(batch)
    with RecordingReader(io.BytesIO(buffer.getvalue())) as reader:
        got = list(reader.iter_frames(batch_frames=7))
        assert reader.report.complete
    for name in ("t_ns", "arbitration_id", "is_extended", "is_remote", "is_error", "dlc", "data"):
        np.testing.assert_array_equal(np.concatenate([getattr(g, name) for g in got]), getattr(batch, name))


@settings(max_examples=200, deadline=None)
@given(st.binary(max_size=400))
def test_garbage_after_the_magic_is_reported_not_raised(tail):
    with RecordingReader(io.BytesIO(MAGIC + tail)) as reader:
        frames = sum(len(b) for b in reader.iter_frames())
        assert frames == 0 and not reader.report.complete
        reader.metadata, reader.attachments, reader.channels  # noqa: B018 - must not raise either
