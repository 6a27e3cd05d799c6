"""The dashboard sink sends the 1 kHz bridge signal in pieces of 100 ms of frame time, losing none."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from bridge.batch_decode import BatchDecoder
from bridge.frames import frames_from_messages
from daq.dashboard import Dashboard
from daq.sinks import BRIDGE_SIGNAL, DashboardSink


@pytest.fixture(scope="module")
def rig_frames(emulate):
    """One second of the rig's frames, in the small batches a live logger takes (4 frames each)."""
    frames = frames_from_messages(emulate(1.0))
    decoder = BatchDecoder()
    batches = [frames.slice(i, min(i + 4, len(frames))) for i in range(0, len(frames), 4)]
    return frames, [(batch, decoder.decode(batch)) for batch in batches]


def _feed(tmp_path: Path, rig_frames, monkeypatch, quiet_after: int | None = None):
    """Feed the batches to a DashboardSink in save mode; returns the (t_ns, values) of each call."""
    dashboard = Dashboard("save", tmp_path / "sink.rrd")
    sent: list[tuple[np.ndarray, np.ndarray]] = []
    original = dashboard.log_signal

    def spy(entity, t_ns, values):
        assert entity == BRIDGE_SIGNAL
        sent.append((np.asarray(t_ns).copy(), np.asarray(values).copy()))
        original(entity, t_ns, values)

    monkeypatch.setattr(dashboard, "log_signal", spy)
    sink = DashboardSink(dashboard)
    for index, (batch, decoded) in enumerate(rig_frames[1]):
        sink.write_frames(batch, decoded)
        if index == quiet_after:
            sink.poll()
    sink.close()
    return sent


def test_one_call_per_100_ms_of_frames_and_every_sample_sent(tmp_path, rig_frames, monkeypatch):
    frames, batches = rig_frames
    sent = _feed(tmp_path, rig_frames, monkeypatch)
    bridge = BatchDecoder().decode(frames).messages["TorqueBridge"]
    assert len(bridge) >= 1000 and len(batches) > 300
    assert 9 <= len(sent) <= 11  # 1 s of frames: ten pieces (the last one at close)
    spans = [int(t[-1] - t[0]) for t, _ in sent[:-1]]
    assert min(spans) >= 100_000_000
    t0 = int(frames.t_ns.min())
    np.testing.assert_array_equal(np.concatenate([t for t, _ in sent]), bridge.t_ns - t0)
    np.testing.assert_array_equal(np.concatenate([v for _, v in sent]), bridge.signals["BridgeCounts"])


def test_a_quiet_bus_sends_what_is_pending(tmp_path, rig_frames, monkeypatch):
    sent = _feed(tmp_path, rig_frames, monkeypatch, quiet_after=2)
    assert sum(len(t) for t, _ in sent[:1]) < 12  # the first piece went at the poll, after 3 batches
