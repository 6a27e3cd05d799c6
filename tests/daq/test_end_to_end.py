"""End to end on the embedded virtual bus: rig + logger, measured vs truth, MCAP and .rrd checks,
analyze == live, and determinism."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from daq.cli import main
from daq.mcapio import RecordingReader

RERUN = Path(sys.executable).with_name("rerun")
#: the stated sensor error budget of the logger over a run (docs/logger.md)
FORCE_BUDGET = 0.03  # relative, mean tractive force
SLIP_BUDGET = 0.015  # absolute, mean slip


def lgp30_json(capsys, *argv: str) -> dict:
    assert main([*argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


@pytest.fixture(scope="module")
def live_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("run")
    mcap, rrd = out / "run.mcap", out / "run.rrd"
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "daq",
            "run",
            "--distance",
            "60",
            "--record",
            str(mcap),
            "--rerun",
            "save",
            str(rrd),
            "--json",
        ],
        capture_output=True,
        text=True,
        timeout=300,
        check=True,
    )
    return json.loads(proc.stdout), mcap, rrd


def test_summary_keys_and_zero_loss(live_run):
    summary, mcap, _ = live_run
    keys = [
        "frames_received",
        "identified",
        "identified_by_station",
        "adequacy",
        "frames_lost",
        "counter_gaps_unresolved",
        "frames_rejected",
        "distance_m",
        "duration_s",
        "tractive_force_kn_mean",
        "slip_mean",
        "model_variability_pct",
        "stuck_events",
        "mobility",
        "model_setup",
        "recording",
        "truth",
    ]
    assert set(keys) <= set(summary)
    assert summary["frames_received"] == summary["truth"]["frames_sent"] > 10_000
    assert summary["frames_lost"] == summary["counter_gaps_unresolved"] == summary["frames_rejected"] == 0
    assert summary["recording"] == str(mcap)
    assert 55 < summary["distance_m"] < 61


def test_measured_matches_truth_within_budget(live_run):
    summary, _, _ = live_run
    truth = summary["truth"]
    assert summary["tractive_force_kn_mean"] == pytest.approx(
        truth["tractive_force_kn_mean"], rel=FORCE_BUDGET
    )
    assert summary["slip_mean"] == pytest.approx(truth["slip_mean"], abs=SLIP_BUDGET)


def test_analyze_reproduces_the_live_numbers(live_run, capsys):
    summary, mcap, _ = live_run
    offline = lgp30_json(capsys, "analyze", str(mcap))
    for key, value in summary.items():
        if key not in ("truth", "stop_reason"):  # why the live run stopped: not in the frames
            assert offline[key] == value, key


def test_mcap_reads_back_with_the_mcap_library(live_run):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    summary, mcap, _ = live_run
    with open(mcap, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        topics = {ch.topic for ch in reader.get_summary().channels.values()}
        frames = sum(1 for _ in reader.iter_decoded_messages(topics=["/can/virtual"]))
    assert frames == summary["frames_received"]
    assert {"/derived/TractiveState", "/derived/Verdict", "/decoded/TorqueBridge"} <= topics
    with RecordingReader(mcap) as ours:
        assert {"calibration", "site", "lgp30", "scenario"} <= set(ours.metadata)
        assert {"lgp30.dbc", "scenario.toml"} <= set(ours.attachments)


def test_rerun_accepts_the_mcap_and_the_rrd(live_run):
    _, mcap, rrd = live_run
    check = subprocess.run(
        [str(RERUN), "mcap", "check", str(mcap)], capture_output=True, text=True, timeout=120
    )
    assert check.returncode == 0, check.stdout + check.stderr
    assert "ok" in check.stdout
    verify = subprocess.run(
        [str(RERUN), "rrd", "verify", str(rrd)], capture_output=True, text=True, timeout=120
    )
    assert verify.returncode == 0, verify.stdout + verify.stderr


def test_same_seed_same_summary(capsys):
    a = lgp30_json(capsys, "run", "--distance", "15", "--no-record")
    b = lgp30_json(capsys, "run", "--distance", "15", "--no-record")
    assert a == b
