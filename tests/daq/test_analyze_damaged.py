"""`lgp30 analyze` on truncated and unreadable recordings: read what is readable, say what was lost."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from daq.cli import main

SAMPLE = Path(__file__).resolve().parents[2] / "recordings" / "26kn-15pct-12kmh.mcap"


@pytest.mark.parametrize("keep", [0.3, 0.75])
def test_a_truncated_recording_is_analysed_up_to_the_cut(tmp_path, capsys, keep):
    data = SAMPLE.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: int(len(data) * keep)])
    assert main(["analyze", str(cut), "--json"]) == 0
    captured = capsys.readouterr()
    summary = json.loads(captured.out)
    full = json.loads(SAMPLE.with_suffix(".json").read_text())
    assert not summary["damage"]["complete"]
    assert f"{cut} is damaged" in captured.err and captured.err.count("\n") == 1
    assert 0.2 * full["frames_received"] < summary["frames_received"] < keep * full["frames_received"] * 1.1
    assert summary["distance_m"] < full["distance_m"]


def test_a_file_with_no_frames_is_an_error_with_status_1(tmp_path, capsys):
    stub = tmp_path / "stub.mcap"
    stub.write_bytes(SAMPLE.read_bytes()[:2000])  # magic, header, schemas: no complete chunk
    assert main(["analyze", str(stub)]) == 1
    err = capsys.readouterr().err
    assert "no frame could be read" in err and "Traceback" not in err


def test_not_a_recording_is_a_one_line_error(tmp_path, capsys):
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"this is not an MCAP file\n")
    assert main(["analyze", str(junk)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "junk.mcap" in err
