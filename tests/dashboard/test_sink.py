"""The dashboard sink sends the 1 kHz bridge signal in pieces of 100 ms of frame time, losing none."""

from __future__ import annotations

import json
import shlex
import subprocess
import sys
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


def _on_a_full_disk(directory: Path, command: list[str]) -> list[str]:
    """``command`` run with a 256 KiB tmpfs mounted on ``directory`` in a mount namespace of its own."""
    mount = f"mount -t tmpfs -o size=256k lgp30-full {shlex.quote(str(directory))}"
    return ["unshare", "--mount", "sh", "-c", f"{mount} && exec {shlex.join(command)}"]


def test_an_rrd_that_cannot_be_written_to_the_end_is_one_line_after_the_summary(tmp_path):
    """The disk under the .rrd fills mid-run (a small tmpfs): the run still prints its summary,
    says so there, and ends with one line naming the file, not a traceback."""
    disk = tmp_path / "disk"
    disk.mkdir()
    probe = subprocess.run(_on_a_full_disk(disk, ["true"]), capture_output=True, text=True)
    if probe.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs in a mount namespace here: {probe.stderr.strip()}")
    rrd = disk / "run.rrd"
    command = [sys.executable, "-m", "daq", "run", "--distance", "15", "--no-record", "--json"]
    done = subprocess.run(
        _on_a_full_disk(disk, [*command, "--rerun", "save", str(rrd)]),
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=600,
    )
    assert done.returncode == 2, done.stderr
    ours = [line for line in done.stderr.splitlines() if line.startswith("lgp30")]
    assert len(ours) == 1 and ours[0].startswith(f"lgp30 run: error: --rerun save: cannot write {str(rrd)!r}")
    assert "Traceback" not in done.stderr
    summary = json.loads(done.stdout)
    assert summary["dashboard_error"] in ours[0] and summary["frames_received"] > 0
