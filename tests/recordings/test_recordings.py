"""The shipped sample recordings: reproducible byte for byte, and analysed to their live summaries."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from daq.cli import main
from daq.mcapio import RecordingReader

RECORDINGS = Path(__file__).resolve().parents[2] / "recordings"
SHIPPED = sorted(RECORDINGS.glob("*.mcap"))


def test_the_papers_test_matrix_is_shipped():
    names = {p.stem for p in SHIPPED}
    for load in ("26kn", "34.5kn"):
        for pct in (0, 5, 10, 15):
            assert any(n.startswith(f"{load}-{pct}pct-12kmh") for n in names), (load, pct)
    assert {"26kn-15pct-6kmh", "26kn-15pct-10kmh"} <= names
    assert all(p.stat().st_size < 8e6 for p in SHIPPED)


@pytest.mark.parametrize("mcap", SHIPPED, ids=[p.stem for p in SHIPPED])
def test_analyze_reproduces_the_live_summary(mcap, capsys):
    live = json.loads(mcap.with_suffix(".json").read_text())
    assert main(["analyze", str(mcap), "--json"]) == 0
    offline = json.loads(capsys.readouterr().out)
    for key, value in live.items():
        if key not in ("truth", "recording", "stop_reason"):  # why the live run stopped: not in the frames
            assert offline[key] == value, key
    assert offline["damage"]["complete"]
    truth = live["truth"]
    # the logger's view against the plant's own: the stated budget (docs/logger.md)
    assert offline["tractive_force_kn_mean"] == pytest.approx(truth["tractive_force_kn_mean"], rel=0.03)
    assert offline["slip_mean"] == pytest.approx(truth["slip_mean"], abs=0.015)
    assert abs(offline["stuck_events"] - truth["stuck_events"]) <= 2


@pytest.mark.slow
def test_regenerating_a_recording_gives_the_same_bytes(tmp_path):
    name = "26kn-15pct-12kmh"
    out = tmp_path / f"{name}.mcap"
    subprocess.run(
        [
            sys.executable,
            "-m",
            "daq",
            "run",
            "--scenario",
            name,
            "--record",
            str(out),
            "--no-decoded",
            "--json",
        ],
        check=True,
        capture_output=True,
        timeout=300,
    )
    assert out.read_bytes() == (RECORDINGS / f"{name}.mcap").read_bytes()


def test_a_recording_carries_its_setup_and_opens_in_rerun():
    mcap = RECORDINGS / "26kn-15pct-12kmh.mcap"
    with RecordingReader(mcap) as reader:
        assert {"calibration", "site", "scenario", "lgp30"} <= set(reader.metadata)
        assert {"lgp30.dbc", "scenario.toml"} <= set(reader.attachments)
        assert reader.channels == ["/can/virtual"]
    rerun = Path(sys.executable).with_name("rerun")
    check = subprocess.run(
        [str(rerun), "mcap", "check", str(mcap)], capture_output=True, text=True, timeout=120
    )
    assert check.returncode == 0, check.stdout + check.stderr
