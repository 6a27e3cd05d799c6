"""Batch logging makes a fixed number of Rerun calls per batch; mode 'off' makes none."""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import numpy as np
import pytest
import rerun as rr

from daq.dashboard import Dashboard
from daq.records import BusStatistics


@pytest.fixture
def calls(monkeypatch: pytest.MonkeyPatch) -> Counter:
    """Counts the calls of the recording stream's logging methods."""
    counter: Counter = Counter()
    for name in ("send_columns", "log", "set_time"):
        original = getattr(rr.RecordingStream, name)

        def spy(self, *args, _name=name, _original=original, **kwargs):
            counter[_name] += 1
            return _original(self, *args, **kwargs)

        monkeypatch.setattr(rr.RecordingStream, name, spy)
    return counter


def calls_for_one_batch(tmp_path: Path, calls: Counter, batch) -> Counter:
    with Dashboard("save", tmp_path / f"run_{len(batch)}.rrd") as dashboard:
        calls.clear()
        dashboard.log_windows(batch)
        made = Counter(calls)
    return made


def test_calls_per_batch_do_not_grow_with_its_length(tmp_path: Path, calls: Counter, make_windows) -> None:
    small = calls_for_one_batch(tmp_path, calls, make_windows(10))
    large = calls_for_one_batch(tmp_path, calls, make_windows(10_000))
    assert small == large
    assert small["log"] == 0 and small["set_time"] == 0
    assert 10 < small["send_columns"] < 40


def test_a_raw_signal_is_one_call(tmp_path: Path, calls: Counter) -> None:
    with Dashboard("save", tmp_path / "signal.rrd") as dashboard:
        calls.clear()
        dashboard.log_signal("/signals/hub_torque", np.arange(50_000) * 1_000_000, np.zeros(50_000))
        assert calls == Counter(send_columns=1)


def test_off_mode_creates_no_stream_and_logs_nothing(
    tmp_path: Path, calls: Counter, make_windows, monkeypatch: pytest.MonkeyPatch
) -> None:
    def no_stream(*args, **kwargs):
        raise AssertionError("mode 'off' created a RecordingStream")

    monkeypatch.setattr(rr, "RecordingStream", no_stream)
    monkeypatch.chdir(tmp_path)
    dashboard = Dashboard("off")
    dashboard.log_windows(make_windows(100))
    dashboard.log_signal("/signals/hub_torque", np.arange(10), np.zeros(10))
    dashboard.log_bus_stats(0, BusStatistics())
    dashboard.log_event(0, "note")
    dashboard.close()
    dashboard.close()
    assert sum(calls.values()) == 0
    assert list(tmp_path.iterdir()) == []


def test_close_is_idempotent_and_later_logging_is_ignored(tmp_path: Path, make_windows) -> None:
    path = tmp_path / "run.rrd"
    dashboard = Dashboard("save", path)
    dashboard.log_windows(make_windows(5))
    dashboard.close()
    size = path.stat().st_size
    dashboard.close()
    dashboard.log_windows(make_windows(5))
    assert path.stat().st_size == size > 0
