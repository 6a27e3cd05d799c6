"""`lgp30 analyze` on truncated and unreadable recordings: read what is readable, say what was lost."""

from __future__ import annotations

import json

import pytest
from damage_harness import SAMPLE, frame_chunk_spans, swapped

from daq.cli import main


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


def _analyze(tmp_path, capsys, data: bytes) -> tuple[dict, str]:
    path = tmp_path / "damaged.mcap"
    path.write_bytes(data)
    assert main(["analyze", str(path), "--json"]) == 0
    captured = capsys.readouterr()
    return json.loads(captured.out), captured.err


@pytest.mark.parametrize("pair", [(10, 20), (0, 59)])
def test_swapped_chunks_give_the_run_s_numbers_and_are_reported(tmp_path, capsys, pair):
    data = SAMPLE.read_bytes()
    spans = frame_chunk_spans(data)
    summary, err = _analyze(tmp_path, capsys, swapped(data, *(spans[i] for i in pair)))
    full = json.loads(SAMPLE.with_suffix(".json").read_text())
    for key in ("distance_m", "frames_received", "frames_lost", "tractive_force_kn_mean", "slip_mean"):
        assert summary[key] == full[key], key
    assert summary["damage"]["chunks_out_of_order"] > 0 and summary["damage"]["complete"]
    assert err.count("\n") == 1 and "out of time order: analysed in time order" in err


def test_a_bit_flip_in_the_header_length_still_gives_the_run_s_numbers(tmp_path, capsys):
    data = bytearray(SAMPLE.read_bytes())
    data[9 + 2] ^= 0x04  # the Header record's length, third byte
    summary, err = _analyze(tmp_path, capsys, bytes(data))
    full = json.loads(SAMPLE.with_suffix(".json").read_text())
    for key in ("distance_m", "frames_received", "tractive_force_kn_mean", "slip_mean"):
        assert summary[key] == full[key], key
    assert not summary["damage"]["complete"] and "is damaged" in err


GEAR = b"pickup_gear_ratio\x03\x00\x00\x00"  # the key, then the value's u32 length


@pytest.mark.parametrize(("old", "new"), [(b"0.0003672806", b"0.0003672809"), (GEAR + b"1.0", GEAR + b"7.0")])
def test_a_changed_calibration_value_is_reported(tmp_path, capsys, old, new):
    data = SAMPLE.read_bytes()
    assert data.count(old) == 1
    summary, err = _analyze(tmp_path, capsys, data.replace(old, new))
    assert summary["damage"]["metadata"] == {"calibration": "mismatch", "site": "verified"}
    assert err.count("\n") == 1 and "calibration metadata does not match its checksum" in err


def test_the_shipped_recording_verifies(tmp_path, capsys):
    summary, err = _analyze(tmp_path, capsys, SAMPLE.read_bytes())
    assert summary["damage"]["metadata"] == {"calibration": "verified", "site": "verified"}
    assert summary["damage"]["setup_problems"] == [] and err == ""
