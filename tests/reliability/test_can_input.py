"""R1: fuzzed CAN input never crashes the logger, and every frame is accounted for exactly.

``received == decoded + sum(rejected by reason)``, each count equal to an independent per-frame
classification with cantools (:func:`reliability_harness.reference_class`).
"""

from __future__ import annotations

import itertools
import threading
from collections import Counter

import can
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from reliability_harness import CanFuzzer, ReferenceJumps, reference_class, reference_counts

from bridge.batch_decode import BatchDecoder
from bridge.bus import open_bus
from bridge.dbc import load_database
from bridge.frames import FrameBatch
from daq.live import log_bus
from daq.records import WindowBatch

DB = load_database()
CI_FRAMES = 200_000


def _split(frames: FrameBatch, sizes: list[int]) -> list[FrameBatch]:
    edges = np.cumsum([0, *sizes])
    return [FrameBatch(**{k: v[a:b] for k, v in vars(frames).items()}) for a, b in itertools.pairwise(edges)]


def _concat(batches: list[FrameBatch]) -> FrameBatch:
    return FrameBatch(**{k: np.concatenate([getattr(b, k) for b in batches]) for k in vars(batches[0])})


def _check_windows(windows: list[WindowBatch]) -> None:
    """Windows strictly in time order, and every invalid value NaN (never a plausible number)."""
    t = np.concatenate([w.t_ns for w in windows])
    assert np.all(np.diff(t) > 0)
    for w in windows:
        assert np.all(np.isnan(w.slip[~w.slip_valid])) and np.all(
            np.isnan(w.tractive_force_n[~w.force_valid])
        )
        assert np.all(np.isfinite(w.slip[w.slip_valid])) and np.all(
            np.isfinite(w.tractive_force_n[w.force_valid])
        )


def test_fuzzed_frames_through_the_pipeline_are_counted_exactly(make_pipeline):
    rng = np.random.default_rng(20240601)
    fuzzer = CanFuzzer(rng)
    pipeline = make_pipeline()
    expected, per_message, errors, windows = Counter(), Counter(), 0, []
    sent, jumps = 0, ReferenceJumps(DB)
    while sent < CI_FRAMES:
        batch = fuzzer.batch(min(int(rng.integers(1, 8192)), CI_FRAMES - sent))
        classes, decoded = reference_counts(DB, batch, jumps)
        expected += classes
        per_message += decoded
        errors += int(batch.is_error.sum())
        sent += len(batch)
        out = pipeline.process(batch)
        if out is not None:
            windows.append(out)
    summary = pipeline.finish()
    stats = pipeline.stats
    assert stats.received == sent == CI_FRAMES
    assert stats.decoded == expected["decoded"]
    assert stats.rejected == {r: expected[r] for r in stats.rejected}
    assert stats.received == stats.decoded + stats.rejected_total
    assert stats.error_frames == errors
    assert summary["frames_rejected"] == sent - expected["decoded"]
    assert all(count > 1000 for count in expected.values()), expected  # every class really exercised
    assert sum(per_message.values()) == stats.decoded
    _check_windows(windows)


def test_decoded_frames_per_message_match_the_reference():
    fuzzer = CanFuzzer(np.random.default_rng(7))
    batch = fuzzer.batch(20_000)
    decoded = BatchDecoder().decode(batch)
    _, per_message = reference_counts(DB, batch)
    assert {name: len(m) for name, m in decoded.messages.items() if len(m)} == dict(per_message)


def _windows_of(make_pipeline, frames: FrameBatch, sizes: list[int]) -> list[WindowBatch]:
    pipeline = make_pipeline()
    windows = [w for b in _split(frames, sizes) if (w := pipeline.process(b)) is not None]
    pipeline.finish()
    _check_windows(windows)
    return windows


def test_a_clock_jump_costs_bounded_windows_and_keeps_batch_independence(make_pipeline):
    """A timestamp glitch of 31 years neither allocates 10**10 windows nor depends on the batching."""
    fuzzer = CanFuzzer(np.random.default_rng(11))
    first = fuzzer.batch(3000)
    fuzzer.t_ns += 10**18
    frames = _concat([first, fuzzer.batch(3000), fuzzer.batch(3000)])
    pieces = [int(k) for k in np.random.default_rng(3).integers(1, 700, 40)]
    one = _windows_of(make_pipeline, frames, [len(frames)])
    many = _windows_of(make_pipeline, frames, [*pieces, len(frames) - sum(pieces)])
    assert sum(len(w) for w in one) < 100  # 0.45 s of frames, each gap side a few gates
    for column in ("t_ns", "slip", "tractive_force_n", "distance_m", "faults"):
        np.testing.assert_array_equal(
            *(np.concatenate([getattr(w, column) for w in ws]) for ws in (one, many))
        )


def test_late_frames_never_reopen_an_emitted_window(make_pipeline):
    fuzzer = CanFuzzer(np.random.default_rng(12))
    frames = fuzzer.batch(6000)
    late = fuzzer.batch(300)
    late = FrameBatch(**{**vars(late), "t_ns": late.t_ns - 10**18 + 5})  # back to 1970
    windows = _windows_of(make_pipeline, _concat([frames, late, fuzzer.batch(3000)]), [6000, 300, 3000])
    assert sum(len(w) for w in windows) < 100


def _frames_as_messages(frames: FrameBatch) -> list[can.Message]:
    return [
        can.Message(
            timestamp=int(t) / 1e9,
            arbitration_id=int(i),
            is_extended_id=bool(x),
            is_remote_frame=bool(r),
            is_error_frame=bool(e),
            dlc=int(d),
            data=bytes(row[: min(int(d), 8)]),
            check=False,
        )
        for t, i, x, r, e, d, row in zip(
            frames.t_ns,
            frames.arbitration_id,
            frames.is_extended,
            frames.is_remote,
            frames.is_error,
            frames.dlc,
            frames.data,
            strict=True,
        )
    ]


def test_fuzzed_frames_through_a_virtual_bus_and_the_receive_thread(make_pipeline):
    frames = CanFuzzer(np.random.default_rng(5)).batch(20_000)
    expected, _ = reference_counts(DB, frames, ReferenceJumps(DB))
    channel = f"reliability-{threading.get_ident()}"
    sender, receiver_bus = open_bus("virtual", channel), open_bus("virtual", channel)
    pipeline = make_pipeline()
    try:
        for message in _frames_as_messages(frames):
            sender.send(message)
        receiver = log_bus(
            receiver_bus, pipeline, stop=threading.Event(), expected_frames=lambda: len(frames), duration_s=30
        )
    finally:
        sender.shutdown()
        receiver_bus.shutdown()
    pipeline.finish()
    stats = pipeline.stats
    assert receiver.error is None and receiver.overflow == 0
    assert stats.received == len(frames)
    assert stats.decoded == expected["decoded"]
    assert stats.rejected == {r: expected[r] for r in stats.rejected}


frame_strategy = st.tuples(
    st.one_of(st.sampled_from([m.frame_id for m in DB.messages]), st.integers(0, (1 << 29) - 1)),
    st.booleans(),
    st.booleans(),
    st.booleans(),
    st.integers(0, 15),
    st.binary(min_size=8, max_size=8),
)


@settings(max_examples=400, deadline=None)
@given(st.lists(frame_strategy, min_size=1, max_size=40))
def test_decode_path_agrees_with_the_reference_frame_by_frame(rows):
    n = len(rows)
    ids, ext, rtr, err, dlc, data = zip(*rows, strict=True)
    ext = [x and r % 3 == 0 for x, r in zip(ext, range(n), strict=True)]  # mostly 11-bit
    rtr = [x and r % 4 == 0 for x, r in zip(rtr, range(n), strict=True)]
    err = [x and r % 5 == 0 for x, r in zip(err, range(n), strict=True)]
    payload = np.array([np.frombuffer(d, np.uint8) for d in data]).reshape(n, 8)
    frames = FrameBatch(
        t_ns=np.arange(n, dtype=np.int64) * 1000,
        arbitration_id=np.array(ids, np.uint32),
        is_extended=np.array(ext, bool),
        is_remote=np.array(rtr, bool),
        is_error=np.array(err, bool),
        dlc=np.array(dlc, np.uint8),
        data=payload,
    )
    decoded = BatchDecoder().decode(frames)
    where = {int(row): name for name, m in decoded.messages.items() for row in m.rows}
    counts = Counter()
    for i in range(n):
        kind, name = reference_class(DB, ids[i], ext[i], rtr[i], err[i], dlc[i], data[i])
        counts[kind] += 1
        assert where.get(i) == name, (i, kind)
        if name is not None:
            message = decoded.messages[name]
            row = int(np.flatnonzero(message.rows == i)[0])
            expected = DB.get_message_by_name(name).decode(data[i][: dlc[i]], decode_choices=False)
            for signal, value in expected.items():
                assert message.signals[signal][row] == pytest.approx(float(value), rel=1e-12, abs=1e-12)
    assert decoded.received == n
    assert decoded.decoded == counts["decoded"]
    assert decoded.rejected == {r: counts[r] for r in decoded.rejected}
    assert decoded.error_frames == sum(err)
