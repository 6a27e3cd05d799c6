"""The live status line: at most one update a second, the logger's latest values, nothing when piped."""

from __future__ import annotations

import io
import subprocess
import sys

from daq.records import BusStatistics
from daq.status import StatusLine, StatusSink
from model.identify import TractionFit
from tests.dashboard.conftest import build_windows


class FakeClock:
    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


def test_the_line_is_rewritten_at_most_once_per_interval_and_cleared() -> None:
    stream, clock = io.StringIO(), FakeClock()
    line = StatusLine(stream, interval_s=1.0, clock=clock)
    texts = iter(["first", "second", "third"])
    line.update(lambda: next(texts))
    clock.now = 0.5
    line.update(lambda: next(texts))  # not due: text() is not even called
    clock.now = 1.0
    line.update(lambda: next(texts))
    line.close()
    assert stream.getvalue() == "\rfirst\rsecond" + "\r" + " " * 6 + "\r"


def test_the_sink_shows_the_latest_valid_values_frames_and_lost() -> None:
    stream = io.StringIO()
    sink = StatusSink(StatusLine(stream, clock=FakeClock()))
    sink.write_bus_stats(0, BusStatistics(received=0))
    sink.write_windows(build_windows(4, invalid=[3]))
    text = sink.text()
    assert "9.6 km/h" in text and "slip 20.0 %" in text and "F 7.00 kN" in text  # row 2: 5 + 2 kN
    assert text.endswith("0 frames | 0 lost")
    assert stream.getvalue().startswith("\r")


def test_the_sink_ignores_events_and_refits_of_the_identification() -> None:
    stream = io.StringIO()
    sink = StatusSink(StatusLine(stream, clock=FakeClock()))
    fit = TractionFit(
        True, {"T": 1.0e4, "i_K": 0.1}, {"T": (1.0e4, 1.0e4), "i_K": (0.1, 0.1)}, 9, 9.0, 1.0, 1.0, 1.0
    )
    sink.write_event(0, "WARN", "bus gap")
    sink.write_identification(0, fit)  # every pipeline sink takes refits (a live run on a terminal)
    assert sink.text() == "waiting for frames | 0 frames | 0 lost" and stream.getvalue() == ""


def test_nothing_extra_when_stdout_is_not_a_terminal() -> None:
    done = subprocess.run(
        [sys.executable, "-m", "daq", "run", "--max-duration", "2", "--no-record"],
        capture_output=True,
        text=True,
        timeout=300,
        check=True,
    )
    assert "\r" not in done.stdout + done.stderr
    assert done.stdout.startswith("distance")
