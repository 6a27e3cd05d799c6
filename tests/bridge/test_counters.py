"""Lost-frame counting from rolling counters: injected losses are counted exactly."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from bridge.batch_decode import BatchDecoder
from bridge.counters import CounterTracker, lost_per_gap
from daq.records import FrameBatch
from model.errors import ParameterError

CYCLE = 10_000_000  # 10 ms


def _stream(n: int, drop: set[int], jitter_ns: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(t_ns, counter) of frames 0..n-1 sent every CYCLE with counter k mod 16, minus ``drop``."""
    k = np.array([i for i in range(n) if i not in drop], dtype=np.int64)
    t = k * CYCLE + (0 if jitter_ns is None else jitter_ns[k])
    return t, k % 16


def test_no_loss():
    t, c = _stream(100, set())
    assert lost_per_gap(t, c, CYCLE).tolist() == [0] * 99


def test_single_loss():
    t, c = _stream(50, {17})
    lost = lost_per_gap(t, c, CYCLE)
    assert lost.sum() == 1
    assert np.flatnonzero(lost).tolist() == [16]  # the gap between frames 16 and 18


@pytest.mark.parametrize("burst", range(1, 41))
def test_bursts_of_1_to_40_are_exact(burst):
    t, c = _stream(200, set(range(60, 60 + burst)))
    assert lost_per_gap(t, c, CYCLE).sum() == burst


@pytest.mark.parametrize("burst", [15, 16, 17, 31, 32, 33, 40])
def test_bursts_are_exact_with_arrival_jitter(burst):
    rng = np.random.default_rng([7, burst])
    jitter = rng.integers(-CYCLE // 3, CYCLE // 3, size=200)
    t, c = _stream(200, set(range(60, 60 + burst)), jitter)
    assert lost_per_gap(t, c, CYCLE).sum() == burst


def test_counter_alone_is_ambiguous_but_the_time_gap_resolves_it():
    # a burst of 16 looks like no loss to the counter alone: (c1 - c0 - 1) mod 16 == 0
    t, c = _stream(40, set(range(10, 26)))
    gap = int(np.flatnonzero(np.diff(t) > CYCLE)[0])
    assert (c[gap + 1] - c[gap] - 1) % 16 == 0
    assert lost_per_gap(t, c, CYCLE)[gap] == 16


@settings(max_examples=200, deadline=None)
@given(
    drop=st.sets(st.integers(1, 298), max_size=80),
    cuts=st.lists(st.integers(0, 300), max_size=6),
)
def test_tracker_across_batches_equals_injected_loss(drop, cuts):
    t, c = _stream(300, drop)
    tracker = CounterTracker({"RadarSpeed": CYCLE})
    edges = sorted({0, len(t), *(min(x, len(t)) for x in cuts)})
    total = sum(tracker.update("RadarSpeed", t[a:b], c[a:b]) for a, b in itertools.pairwise(edges))
    assert total == tracker.lost["RadarSpeed"] == len(drop)


def test_loss_at_a_batch_boundary_is_counted_once():
    t, c = _stream(64, set(range(30, 35)))
    tracker = CounterTracker({"RadarSpeed": CYCLE})
    boundary = int(np.searchsorted(t, 35 * CYCLE))  # the first frame after the burst starts batch 2
    assert tracker.update("RadarSpeed", t[:boundary], c[:boundary]) == 0
    assert tracker.update("RadarSpeed", t[boundary:], c[boundary:]) == 5
    assert tracker.update("RadarSpeed", t[:0], c[:0]) == 0
    assert tracker.lost == {"RadarSpeed": 5}


def test_tracker_from_dbc_reads_decoded_batches(codec):
    tracker = CounterTracker.from_database()
    assert tracker.cycle_ns["TorqueBridge"] == 1_000_000
    assert tracker.cycle_ns["K3GNGatewayStats"] == 1_000_000_000
    stats = codec["K3GNGatewayStats"]
    kept = [k for k in range(40) if k not in {3, 4, 20}]
    payloads = [
        stats.encode(dict(Polls=k, Timeouts=0, ProtocolErrors=0, Reconnects=0, Counter=k % 16)) for k in kept
    ]
    n = len(kept)
    frames = FrameBatch(
        t_ns=np.array(kept, np.int64) * 1_000_000_000,
        arbitration_id=np.full(n, stats.frame_id, np.uint32),
        is_extended=np.zeros(n, bool),
        is_remote=np.zeros(n, bool),
        is_error=np.zeros(n, bool),
        dlc=np.full(n, 8, np.uint8),
        data=np.frombuffer(b"".join(payloads), np.uint8).reshape(n, 8),
    )
    assert tracker.update_decoded(BatchDecoder().decode(frames)) == 3
    assert tracker.lost["K3GNGatewayStats"] == 3
    assert sum(tracker.lost.values()) == 3


def test_bad_inputs_raise():
    with pytest.raises(ParameterError, match="cycle_ns=0"):
        lost_per_gap(np.zeros(2), np.zeros(2), 0)
    with pytest.raises(ParameterError, match="shape"):
        lost_per_gap(np.zeros(3), np.zeros(2), CYCLE)
    with pytest.raises(ParameterError, match="message='Nope'"):
        CounterTracker({"RadarSpeed": CYCLE}).update("Nope", np.zeros(1), np.zeros(1))


def test_a_sender_stall_without_loss_is_not_counted():
    """Frames stamped on arrival: the sender paused for 10 cycles, the counter says nothing was lost."""
    cycle = 10_000_000
    t = np.array([0, 1, 2, 12, 13]) * cycle
    counter = np.array([0, 1, 2, 3, 4])
    assert lost_per_gap(t, counter, cycle).tolist() == [0, 0, 0, 0]


def test_a_long_burst_needs_the_time_gap_to_show_the_wrap():
    cycle = 10_000_000
    # 18 frames lost: the counter says 2, the time gap (20 cycles) shows one more wrap
    t = np.array([0, 1, 20]) * cycle
    counter = np.array([0, 1, (1 + 19) % 16])
    assert lost_per_gap(t, counter, cycle).tolist() == [0, 18]
