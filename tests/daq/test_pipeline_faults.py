"""Lost frames and missing inputs are flagged per window, and counted exactly."""

from __future__ import annotations

import numpy as np
import pytest

from bridge.frames import FrameBatch, frames_from_messages
from daq.analyze import analyze
from daq.cli._setup import calibration_for, site_of
from daq.records import FAULT_BITS
from model.scenario import load_scenario


@pytest.fixture(scope="module")
def frames(emulate) -> FrameBatch:
    return frames_from_messages(emulate(60.0, distance_m=12))


def run(batch: FrameBatch) -> tuple[dict, np.ndarray, np.ndarray]:
    """The summary, window end times and fault bits of ``batch`` through the logger pipeline."""
    site = site_of(load_scenario("26kn-15pct-12kmh", distance_m=12))
    result = analyze(iter([batch]), calibration_for(site, None), site, keep_windows=True)
    t = np.concatenate([w.t_ns for w in result.windows])
    faults = np.concatenate([w.faults for w in result.windows])
    return result.summary, t, faults


def select(batch: FrameBatch, keep: np.ndarray) -> FrameBatch:
    return FrameBatch(**{k: getattr(batch, k)[keep] for k in batch.__dataclass_fields__})


def test_clean_run_has_no_loss_flags(frames):
    summary, _, faults = run(frames)
    assert summary["frames_lost"] == 0
    assert not (faults & FAULT_BITS["frames_lost"]).any()


def test_dropped_frames_counted_and_flagged_in_their_window(frames):
    radar = np.flatnonzero(frames.arbitration_id == 0x110)
    dropped = radar[200:203]  # three consecutive radar frames, 30 ms
    keep = np.ones(len(frames), bool)
    keep[dropped] = False
    summary, t, faults = run(select(frames, keep))
    assert summary["lost_by_message"] == {"RadarSpeed": 3}
    assert summary["frames_received"] == len(frames) - 3
    flagged = t[(faults & FAULT_BITS["frames_lost"]) > 0]
    gap_end = frames.t_ns[radar[203]]
    assert flagged.size == 1 and flagged[0] - 100_000_000 <= gap_end < flagged[0]


def test_silence_marks_windows_stale(frames):
    t0 = frames.t_ns[0]
    silent = (frames.t_ns > t0 + 2_000_000_000) & (frames.t_ns < t0 + 3_000_000_000)
    _, t, faults = run(select(frames, ~silent))
    stale = (faults & FAULT_BITS["stale_input"]) > 0
    inside = (t > t0 + 2_100_000_000) & (t <= t0 + 3_000_000_000)
    assert stale[inside].all()
    assert not stale[(t > t0 + 3_300_000_000)].any()


def test_frames_delayed_past_their_window_are_counted_late(frames):
    t0 = frames.t_ns[0]
    delayed = (frames.t_ns > t0 + 4_000_000_000) & (frames.t_ns <= t0 + 4_200_000_000)
    reordered = select(frames, np.concatenate((np.flatnonzero(~delayed), np.flatnonzero(delayed))))
    site = site_of(load_scenario("26kn-15pct-12kmh", distance_m=12))
    batches = [reordered.slice(i, min(i + 1000, len(reordered))) for i in range(0, len(reordered), 1000)]
    summary = analyze(iter(batches), calibration_for(site, None), site).summary
    assert summary["frames_received"] == summary["frames_decoded"] == len(frames)
    assert summary["frames_late"] == int(delayed.sum()) > 200  # 0.2 s of frames, behind the whole run
    assert run(frames)[0]["frames_late"] == 0
