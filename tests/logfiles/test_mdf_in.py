"""`lgp30 analyze` and `lgp30 replay` of ASAM MDF 4 CAN bus logging: the numbers of the same frames' MCAP."""

from __future__ import annotations

import gc
import json
import threading

import can
import numpy as np
import pytest

from daq.cli import main
from daq.mdfio import read_mdf_frames
from daq.replay import open_frames

SCENARIO = "26kn-15pct-12kmh"


def _figures(capsys, path, *extra: str) -> dict:
    assert main(["analyze", str(path), "--json", *extra]) == 0
    return json.loads(capsys.readouterr().out)


def test_an_asammdf_written_file_reads_back_every_frame_to_the_ns(tmp_path, run_frames, asammdf_file):
    path = tmp_path / "run.mf4"
    asammdf_file(path, run_frames)
    read = read_mdf_frames(path)
    for name in ("t_ns", "arbitration_id", "is_extended", "is_remote", "is_error", "dlc", "data"):
        np.testing.assert_array_equal(getattr(read.frames, name), getattr(run_frames, name), err_msg=name)
    assert set(read.bus_channel.tolist()) == {1}


def test_an_asammdf_written_file_analyses_to_the_shipped_runs_numbers(
    tmp_path, capsys, run_frames, run_figures, asammdf_file
):
    path = tmp_path / "run.mf4"
    asammdf_file(path, run_frames)
    summary = _figures(capsys, path, "--scenario", SCENARIO)
    assert {key: summary[key] for key in run_figures} == run_figures


def test_a_python_can_mf4writer_file_analyses_as_its_mcap_twin(tmp_path, capsys, run_frames, as_messages):
    """can.logger's two writers fed the same live-clock messages: MF4 and MCAP give the same figures.

    The messages sit 0.4 ms off the run's ms grid on today's clock, as a live capture does; MF4Writer
    keeps times relative to a float epoch start, exact to the 0.24 µs of float epoch seconds.
    """
    frames = run_frames.slice(0, 30_000)
    shift = 1_797_000_000.0004 - frames.t_ns[0] / 1e9
    files = {suffix: tmp_path / f"live{suffix}" for suffix in (".mf4", ".mcap")}
    for path in files.values():
        with can.Logger(path) as writer:
            for message in as_messages(frames, shift):
                writer.on_message_received(message)
    mf4, mcap = (_figures(capsys, files[s], "--scenario", SCENARIO) for s in (".mf4", ".mcap"))
    assert mf4["frames_received"] == len(frames)
    keys = ("tractive_force_kn_mean", "slip_mean", "mobility", "frames_lost", "distance_m")
    assert {k: mf4[k] for k in keys} == {k: mcap[k] for k in keys}


def test_topic_selects_the_bus_channels_of_an_mdf_file(tmp_path, capsys, run_frames, asammdf_file):
    path = tmp_path / "run.mf4"
    asammdf_file(path, run_frames.slice(0, 2000), bus_channel=2)
    assert _figures(capsys, path, "--scenario", SCENARIO, "--topic", "2")["frames_received"] == 2000
    assert main(["analyze", str(path), "--scenario", SCENARIO, "--topic", "1"]) == 1
    assert "no frame could be read" in capsys.readouterr().err


# asammdf's MDF4.__del__ trips over the half-built object a failed open leaves: its warning, not ours
@pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning")
@pytest.mark.parametrize("content", [b"", b"MDF     4.10    not really an MDF file" * 3])
def test_a_file_that_is_not_mdf_is_a_one_line_error(tmp_path, capsys, content):
    path = tmp_path / "bad.mf4"
    path.write_bytes(content)
    assert main(["analyze", str(path), "--scenario", SCENARIO]) == 2
    gc.collect()  # asammdf's half-built object goes here, under this test's filter
    err = capsys.readouterr().err
    assert f"{path}: not a readable MDF file" in err and err.count("\n") == 1 and "Traceback" not in err


def test_an_mdf_file_without_can_logging_is_a_one_line_error(tmp_path, capsys):
    from asammdf import MDF, Signal

    path = tmp_path / "analog.mf4"
    mdf = MDF(version="4.10")
    mdf.append(Signal(np.arange(5.0), np.arange(5.0), name="Speed", unit="m/s"))
    mdf.save(path)
    mdf.close()
    assert main(["analyze", str(path), "--scenario", SCENARIO]) == 2
    assert "holds no CAN bus logging" in capsys.readouterr().err


def test_replay_plays_an_mdf_file_in_time_order(tmp_path, run_frames, asammdf_file):
    frames = run_frames.slice(0, 500)
    path = tmp_path / "run.mf4"
    asammdf_file(path, frames, bus_channel=3)
    source = open_frames(path)
    played = list(source)
    assert [m.arbitration_id for m in played] == frames.arbitration_id.tolist()
    assert [round(m.timestamp * 1e9) for m in played] == frames.t_ns.tolist()
    assert {m.channel for m in played} == {"3"} and source.lost == ""
    assert list(open_frames(path, ["1"])) == []


def test_lgp30_replay_sends_an_mdf_files_frames(tmp_path, capsys, run_frames, asammdf_file):
    frames = run_frames.slice(0, 300)
    path = tmp_path / "run.mf4"
    asammdf_file(path, frames)
    received: list[can.Message] = []
    with can.Bus(interface="virtual", channel="mdf-replay") as bus:
        done = threading.Event()

        def listen() -> None:
            while len(received) < len(frames):
                message = bus.recv(timeout=5)
                if message is None:
                    break
                received.append(message)
            done.set()

        thread = threading.Thread(target=listen)
        thread.start()
        assert main(["replay", str(path), "--max", "-i", "virtual", "-c", "mdf-replay", "--no-progress"]) == 0
        thread.join(10)
    assert [bytes(m.data) for m in received] == [
        bytes(row[:dlc]) for row, dlc in zip(frames.data, frames.dlc, strict=True)
    ]
