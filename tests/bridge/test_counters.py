"""Lost-frame counting from rolling counters (certain loss exact, unresolved gaps apart) and the
rejection of implausible pulse-count jumps, on hand-built frames."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from bridge.batch_decode import STATUS, BatchDecoder
from bridge.counters import CounterTracker, JumpFilter, PulseLimit, lost_per_gap, unresolved_per_gap
from daq.records import FrameBatch
from model.errors import ParameterError

CYCLE = 10_000_000  # 10 ms


def _frames(frame_id: int, t_ns: np.ndarray, payloads: list[bytes]) -> FrameBatch:
    """8-byte data frames of ``frame_id`` carrying ``payloads`` at ``t_ns``."""
    n = len(payloads)
    return FrameBatch(
        t_ns=t_ns,
        arbitration_id=np.full(n, frame_id, np.uint32),
        is_extended=np.zeros(n, bool),
        is_remote=np.zeros(n, bool),
        is_error=np.zeros(n, bool),
        dlc=np.full(n, 8, np.uint8),
        data=np.frombuffer(b"".join(payloads), np.uint8).reshape(n, 8),
    )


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


@pytest.mark.parametrize("burst", range(1, 16))
def test_bursts_of_1_to_15_are_exact(burst):
    t, c = _stream(200, set(range(60, 60 + burst)))
    assert lost_per_gap(t, c, CYCLE).sum() == burst
    assert not unresolved_per_gap(t, c, CYCLE).any()


@pytest.mark.parametrize("burst", range(16, 41))
def test_bursts_of_16_or_more_count_the_residue_and_one_unresolved_gap(burst):
    t, c = _stream(200, set(range(60, 60 + burst)))
    assert lost_per_gap(t, c, CYCLE).sum() == burst % 16  # certainly lost
    assert unresolved_per_gap(t, c, CYCLE).tolist() == [k == 59 for k in range(len(t) - 1)]


@pytest.mark.parametrize("burst", [1, 7, 13, 14, 15, 16, 17, 31, 32, 33, 40])
def test_bursts_with_arrival_jitter(burst):
    rng = np.random.default_rng([7, burst])
    jitter = rng.integers(-CYCLE // 3, CYCLE // 3, size=200)
    t, c = _stream(200, set(range(60, 60 + burst)), jitter)
    assert lost_per_gap(t, c, CYCLE).sum() == burst % 16
    assert unresolved_per_gap(t, c, CYCLE).sum() == (burst >= 16)


def test_a_burst_of_16_is_an_unresolved_gap_not_a_loss():
    # a burst of 16 looks like no loss to the counter: (c1 - c0 - 1) mod 16 == 0; only time shows a gap
    t, c = _stream(40, set(range(10, 26)))
    gap = int(np.flatnonzero(np.diff(t) > CYCLE)[0])
    assert (c[gap + 1] - c[gap] - 1) % 16 == 0
    assert lost_per_gap(t, c, CYCLE)[gap] == 0 and unresolved_per_gap(t, c, CYCLE)[gap]


def _runs(drop: set[int]) -> list[int]:
    """Lengths of the runs of consecutive dropped frame numbers."""
    runs: list[int] = []
    for k in sorted(drop):
        if runs and k - 1 in drop:
            runs[-1] += 1
        else:
            runs.append(1)
    return runs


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
    runs = _runs(drop)
    assert total == tracker.lost["RadarSpeed"] == sum(n % 16 for n in runs)
    assert tracker.unresolved["RadarSpeed"] == sum(n >= 16 for n in runs)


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
    frames = _frames(stats.frame_id, np.array(kept, np.int64) * 1_000_000_000, payloads)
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


def test_a_long_burst_is_its_residue_and_an_unresolved_gap():
    cycle = 10_000_000
    # 18 frames lost: the counter says 2 for certain; the time gap (20 cycles) may hide one more wrap
    t = np.array([0, 1, 20]) * cycle
    counter = np.array([0, 1, (1 + 19) % 16])
    assert lost_per_gap(t, counter, cycle).tolist() == [0, 2]
    assert unresolved_per_gap(t, counter, cycle).tolist() == [False, True]


def test_a_slow_sender_that_stalls_and_sends_its_backlog_loses_nothing():
    """As under TCG: the sender falls 30 cycles behind, then sends the late frames at once (stamped on
    arrival, 50 us apart); every frame arrived, so nothing is lost, and the stall is one unresolved gap."""
    k = np.arange(100)
    backlog = (k >= 40) & (k < 70)
    arrival = np.where(k < 40, k * CYCLE, k * CYCLE + 1_500_000)  # after the backlog: on cycle again
    arrival[backlog] = 70 * CYCLE + (k[backlog] - 40) * 50_000
    assert np.all(np.diff(arrival) > 0)
    tracker = CounterTracker({"RadarSpeed": CYCLE})
    assert tracker.update("RadarSpeed", arrival, k % 16) == 0
    assert tracker.lost["RadarSpeed"] == 0 and tracker.unresolved["RadarSpeed"] == 1


def _radar_frames(counts: list[int], t_ns: list[int], codec) -> FrameBatch:
    """RadarSpeed frames built with the DBC: the given cumulative counts at the given times."""
    radar = codec["RadarSpeed"]
    payloads = [
        radar.encode(
            dict(PulseCount=n, PulseRate=433.3, LastEdgeAge=0.001, Quality=90, SignalValid=1, Counter=i % 16)
        )
        for i, n in enumerate(counts)
    ]
    return _frames(radar.frame_id, np.array(t_ns, np.int64), payloads)


def _kept_counts(
    jumps: JumpFilter, frames: FrameBatch, cuts: list[int] = ()
) -> tuple[list[int], int, list[int]]:
    """(kept PulseCounts, frames rejected as implausible, per-frame status) over batches cut at ``cuts``."""
    decoder, kept, rejected, status = BatchDecoder(), [], 0, []
    edges = sorted({0, len(frames), *(min(x, len(frames)) for x in cuts)})
    for a, b in itertools.pairwise(edges):
        decoded = jumps.apply(decoder.decode(frames.slice(a, b)))
        kept += decoded.messages["RadarSpeed"].signals["PulseCount"].astype(int).tolist()
        rejected += decoded.rejected["implausible_jump"]
        status += decoded.status.tolist()
        assert decoded.received == decoded.decoded + sum(decoded.rejected.values())
    return kept, rejected, status


def test_jump_limits_come_from_the_dbc_pulse_rate_range():
    limits = JumpFilter.from_database().limits
    assert set(limits) == {"RadarSpeed", "WheelPickup"}
    assert limits["RadarSpeed"] == PulseLimit(max_rate_hz=6553.5, cycle_ns=CYCLE, modulus=65536)


def test_a_cansend_frame_700_pulses_ahead_is_rejected_alone(codec):
    """``cansend`` of a radar frame 700 pulses ahead 10 ms after the last (70 kHz, the DBC's rate
    range ends at 6553.5 Hz): rejected and counted, the next frames go on from the last good count."""
    counts = [1000 + 4 * k for k in range(10)]
    times = [k * CYCLE for k in range(10)]
    counts.insert(5, counts[4] + 700)
    times.insert(5, times[4] + 2_000_000)
    kept, rejected, status = _kept_counts(JumpFilter.from_database(), _radar_frames(counts, times, codec))
    assert rejected == 1 and kept == [1000 + 4 * k for k in range(10)]
    assert status == [0] * 5 + [STATUS["implausible_jump"]] + [0] * 5


def test_a_restarted_count_costs_one_frame_and_a_wrap_is_no_jump(codec):
    counts = [65530, 65534, 2, 6, 10, 500, 504, 508]  # wraps at 65536, then the sensor restarts at 500
    kept, rejected, _ = _kept_counts(
        JumpFilter.from_database(), _radar_frames(counts, [k * CYCLE for k in range(8)], codec)
    )
    assert rejected == 1 and kept == [65530, 65534, 2, 6, 10, 504, 508]


def test_a_late_frame_with_its_lower_count_is_kept_and_a_count_ahead_in_the_past_is_not(codec):
    counts, times = [100, 104, 108, 112, 106, 116], [0, 1, 2, 3, 1, 4]
    times = [k * CYCLE for k in times]
    kept, rejected, _ = _kept_counts(JumpFilter.from_database(), _radar_frames(counts, times, codec))
    assert rejected == 0 and kept == counts
    counts[4] = 900  # stamped before the last frame, yet 788 pulses ahead of it
    kept, rejected, _ = _kept_counts(JumpFilter.from_database(), _radar_frames(counts, times, codec))
    assert rejected == 1 and kept == [100, 104, 108, 112, 116]


@settings(max_examples=100, deadline=None)
@given(
    jumps=st.dictionaries(st.integers(1, 118), st.integers(100, 60_000), max_size=8),
    cuts=st.lists(st.integers(0, 120), max_size=6),
)
def test_jump_rejection_does_not_depend_on_batching(codec, jumps, cuts):
    counts = [(4 * k + jumps.get(k, 0)) % 65536 for k in range(120)]
    frames = _radar_frames(counts, [k * CYCLE for k in range(120)], codec)
    assert _kept_counts(JumpFilter.from_database(), frames, cuts) == _kept_counts(
        JumpFilter.from_database(), frames
    )


def _one_by_one(counts: list[int], times: list[int]) -> list[int]:
    """The rule of JumpFilter, frame by frame (the oracle): a frame is kept when its count can follow
    the last kept frame's at the DBC's largest PulseRate, or the frame rejected just before it."""

    def plausible(a: tuple[int, int], t: int, c: int) -> bool:
        dt = t - a[0]
        step = ((c - a[1]) if dt >= 0 else (a[1] - c)) % 65536
        return step <= 6553.5 * (abs(dt) + CYCLE) / 1e9 + 1

    kept, reference, rejected = [], (times[0], counts[0]), None
    for t, c in zip(times, counts, strict=True):
        if plausible(reference, t, c) or (rejected is not None and plausible(rejected, t, c)):
            kept.append(c)
            reference, rejected = (t, c), None
        else:
            rejected = (t, c)
    return kept


@settings(max_examples=100, deadline=None)
@given(
    jumps=st.dictionaries(st.integers(0, 199), st.integers(0, 65_535), max_size=20),
    cuts=st.lists(st.integers(0, 200), max_size=4),
)
def test_jump_rejection_keeps_what_the_frame_by_frame_rule_keeps(codec, jumps, cuts):
    """Runs of plausible frames are judged at once; the result is the sequential rule's, jumps in a
    row, restarts and jumps at batch edges included."""
    counts = [(4 * k + jumps.get(k, 0)) % 65536 for k in range(200)]
    times = [k * CYCLE for k in range(200)]
    kept, rejected, _ = _kept_counts(JumpFilter.from_database(), _radar_frames(counts, times, codec), cuts)
    assert kept == _one_by_one(counts, times) and rejected == 200 - len(kept)
