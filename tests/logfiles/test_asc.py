"""ASC logs that python-can's ASCWriter wrote analyse to the numbers of the same frames' MCAP.

ASCWriter stores times relative to the first frame; analyse puts them back on the clock of the
``Begin Triggerblock`` line, since the logger's windows are fixed periods of absolute frame time.
"""

from __future__ import annotations

import json
from datetime import datetime

import can
from hypothesis import given, settings
from hypothesis import strategies as st

from daq.cli import main
from daq.logfiles import asc_start_ns


def test_an_asc_of_a_shipped_run_analyses_to_its_numbers(
    tmp_path, capsys, run_frames, run_figures, as_messages
):
    path = tmp_path / "run.asc"
    with can.Logger(path) as writer:
        for message in as_messages(run_frames, channel=0):
            writer.on_message_received(message)
    assert main(["analyze", str(path), "--json", "--scenario", "26kn-15pct-12kmh"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert {key: summary[key] for key in run_figures} == run_figures


@settings(max_examples=40, deadline=None)
@given(
    st.datetimes(min_value=datetime(2001, 1, 1), max_value=datetime(2090, 12, 31)).map(
        lambda t: t.timestamp()
    )
)
def test_the_trigger_block_time_is_the_first_frames_time_to_the_millisecond(tmp_path_factory, timestamp):
    path = tmp_path_factory.mktemp("asc") / "one.asc"
    with can.ASCWriter(path) as writer:
        writer.on_message_received(can.Message(timestamp=timestamp, arbitration_id=0x100, data=b"\x01"))
    expected = round(timestamp * 1e6) // 1000 * 1_000_000  # python-can writes whole ms, truncated
    assert asc_start_ns(path) == expected


def test_a_vector_style_trigger_block_with_am_pm_is_read(tmp_path):
    path = tmp_path / "vector.asc"
    path.write_text(
        "date Wed Dec 16 07:08:09.123 pm 2026\nbase hex  timestamps absolute\n"
        "Begin Triggerblock Wed Dec 16 07:08:09.123 pm 2026\n   0.000000 Start of measurement\n"
    )
    expected = datetime(2026, 12, 16, 19, 8, 9).timestamp()
    assert asc_start_ns(path) == round(expected) * 10**9 + 123_000_000


def test_a_trigger_block_with_an_impossible_date_is_a_one_line_error(tmp_path, capsys):
    path = tmp_path / "bad.asc"
    path.write_text("Begin Triggerblock Wed Feb 31 07:08:09.123 2026\n 0.000100 1  100 Rx d 1 01\n")
    assert main(["analyze", str(path), "--scenario", "26kn-15pct-12kmh"]) == 2
    err = capsys.readouterr().err
    assert "Begin Triggerblock time" in err and "is not a date" in err and err.count("\n") == 1
