"""R3: a killed, interrupted or disk-full logger leaves a readable recording and says what happened."""

from __future__ import annotations

import json
import os
import shlex
import signal
import subprocess
import time

import numpy as np
import pytest
from conftest import LGP30, ROOT

from daq.mcapio import RecordingReader

#: the recorder writes each half second of frame time out as chunks (lgp30 run's RecorderSink)
FLUSH_INTERVAL_S = 0.5
#: allowance for the windows' lag and scheduling on a loaded 2-core machine [s]
SLACK_S = 0.5


def _start(path, *extra: str) -> subprocess.Popen:
    return subprocess.Popen(
        [*LGP30, "run", "--realtime", "--record", str(path), "--json", *extra],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def _frames(path) -> tuple[np.ndarray, object]:
    with RecordingReader(path) as reader:
        t_ns = np.concatenate([np.zeros(0, np.int64), *(b.t_ns for b in reader.iter_frames())])
        return t_ns, reader.report


def _size_changes(
    path, child: subprocess.Popen, frames: int, then_s: float, limit_s: float = 120
) -> list[int]:
    """Wall times [ns] of the changes of ``path``'s size until it holds more than ``frames`` frames,
    and for ``then_s`` after.

    A readiness check, not a timing assertion: ``then_s`` places the caller's next step within a
    flush interval, and ``limit_s`` only stops a run that never gets there.
    """
    changes, size, deadline, ready_at = [], 0, time.monotonic() + limit_s, None
    while time.monotonic() < deadline and child.poll() is None:
        new = path.stat().st_size if path.exists() else 0
        if new != size:
            changes.append(time.time_ns())
            size = new
            if ready_at is None and _frames(path)[0].size > frames:
                ready_at = time.monotonic()
        if ready_at is not None and time.monotonic() - ready_at >= then_s:
            return changes
        time.sleep(0.01)
    raise AssertionError(f"{path}: not more than {frames} frames recorded before the run ended or stalled")


@pytest.mark.slow
def test_sigkill_mid_run_loses_at_most_one_flush_interval(tmp_path):
    path = tmp_path / "killed.mcap"
    child = _start(path)
    flushes = _size_changes(path, child, 1000, then_s=0.3)  # two intervals on disk, then kill within one
    killed_at = time.time_ns()
    child.send_signal(signal.SIGKILL)
    child.communicate(timeout=10)
    assert child.returncode == -signal.SIGKILL
    t_ns, report = _frames(path)
    assert t_ns.size > 1000 and np.all(np.diff(t_ns) >= 0)
    assert not report.complete and "no valid summary" in report.reason
    last_flush = max(t for t in flushes if t <= killed_at)
    assert (killed_at - last_flush) / 1e9 < FLUSH_INTERVAL_S + SLACK_S
    assert report.last_good_t_ns == int(t_ns.max())


@pytest.mark.slow
@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_sigint_and_sigterm_finish_with_a_summary_and_a_complete_file(tmp_path, signum):
    path = tmp_path / "stopped.mcap"
    child = _start(path)
    _size_changes(path, child, 0, then_s=0)  # ready: the running logger has written frames
    child.send_signal(signum)
    out, err = child.communicate(timeout=30)
    assert child.returncode == 0, err
    summary = json.loads(out)
    t_ns, report = _frames(path)
    assert report.complete and report.chunks_damaged == 0
    assert summary["frames_received"] == t_ns.size > 100
    assert summary["recording"] == str(path)
    assert "Traceback" not in err


def test_full_disk_is_one_clear_error_and_a_readable_file(tmp_path):
    path = tmp_path / "full.mcap"
    limit_blocks = 300  # ulimit -f: 300 KiB, reached after a few chunks; Python ignores SIGXFSZ -> EFBIG
    command = f"ulimit -f {limit_blocks}; exec {shlex.join(LGP30)} run --record {path} --json --distance 100"
    done = subprocess.run(["bash", "-c", command], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and str(path) in lines[0] and "File too large" in lines[0], done.stderr
    good = int(lines[0].split("readable up to byte ")[1].split()[0])
    assert os.path.getsize(path) == good <= limit_blocks * 1024
    t_ns, report = _frames(path)
    assert t_ns.size > 0 and report.chunks_damaged == 0 and not report.complete
