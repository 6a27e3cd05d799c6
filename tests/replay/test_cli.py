"""``lgp30 replay``: options, closing count, errors on one line, SIGINT/SIGTERM."""

from __future__ import annotations

import json
import signal
import subprocess
import time
from pathlib import Path

import pytest
from lgp30_cli import LGP30

from daq.cli import main


def test_replays_onto_the_named_virtual_channel_and_counts(tmp_path, build, collector, capsys):
    batch = build.rig_like(0.2)
    path = build.write_recording(tmp_path / "run.mcap", batch)
    bus = collector()
    assert main(["replay", str(path), "-c", bus.channel, "--rate", "4", "--json"]) == 0
    assert build.as_tuples(bus.drain()) == build.expected(batch)
    out, err = capsys.readouterr()
    stats = json.loads(out)
    assert stats["sent"] == len(batch) and stats["passes"] == 1 and stats["late_p99_us"] is not None
    assert err.count("\n") == 1 and f"sent {len(batch)} frames (0 refused, 0 skipped)" in err
    assert "\r" not in err  # no progress bar when stderr is not a terminal


def test_options_reach_the_player(tmp_path, build, collector, capsys):
    batch = build.rig_like(0.1)
    path = build.write_recording(tmp_path / "run.mcap", batch)
    bus = collector()
    argv = ["replay", str(path), "-c", bus.channel, "--max", "--loop", "2", "--filter", "0x110"]
    assert main([*argv, "--start", "0.02", "--end", "0.05"]) == 0
    assert [m.arbitration_id for m in bus.drain()] == [0x110] * 8  # 20, 30, 40, 50 ms, twice
    assert "2 passes" in capsys.readouterr().err


def test_map_sends_each_topic_to_its_channel(tmp_path, build, collector):
    build.write_two_topics(tmp_path / "two.mcap", 20)
    a, b = collector(), collector()
    argv = ["replay", str(tmp_path / "two.mcap"), "--max", "--map", f"/can/a={a.channel}"]
    assert main([*argv, "--map", f"/can/b={b.channel}"]) == 0
    assert {m.arbitration_id for m in a.drain()} == {0x200} and {m.arbitration_id for m in b.drain()} == {
        0x201
    }
    assert main(["replay", str(tmp_path / "two.mcap"), "--max", "-c", a.channel, "--topic", "/can/b"]) == 0
    assert {m.arbitration_id for m in a.drain()} == {0x201}


def test_truncated_file_exits_0_with_the_loss_on_stderr(tmp_path, build, capsys):
    path = build.write_recording(tmp_path / "run.mcap", build.rig_like(3.0), flush_interval_s=0.5)
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    assert main(["replay", str(path), "--max"]) == 0
    err = capsys.readouterr().err
    assert "damaged recording, replayed what was readable" in err and "sent " in err
    path.write_bytes(data[:200])  # the header and little else: nothing to send
    assert main(["replay", str(path), "--max"]) == 2
    assert "error: " in capsys.readouterr().err


@pytest.mark.parametrize(
    ("extra", "named"),
    [
        (["--rate", "0"], "argument --rate: '0': must be > 0"),
        (["--rate", "fast"], "argument --rate: 'fast': not a number"),
        (["--loop", "-2"], "argument --loop: '-2': must be >= 0"),
        (["--loop", "1.5"], "argument --loop: '1.5': not an integer"),
        (["--start", "-1"], "argument --start: '-1': must be >= 0 s"),
        (["--end", "0"], "--end = 0.0"),
        (["--skip-gaps", "0"], "--skip-gaps = 0.0"),
        (["--skip-gaps", "inf"], "argument --skip-gaps: 'inf': must be a finite number"),
        (["--rate", "1", "--max"], "argument --max: not allowed with argument --rate"),
        (["-b", "-500"], "argument -b/--bitrate: '-500': must be >= 1000 bit/s"),
        (["--filter", "0xZZ"], "--filter '0xZZ'"),
        (["--map", "vcan1"], "--map 'vcan1'"),
        (["--topic", "/can/nope"], "--topic '/can/nope'"),
        (["-i", "nosuchbus"], "unknown interface 'nosuchbus'"),
    ],
)
def test_bad_options_exit_2_with_one_line(tmp_path, build, capsys, extra, named):
    path = build.write_recording(tmp_path / "run.mcap", build.rig_like(0.01))
    assert main(["replay", str(path), *extra]) == 2
    err = capsys.readouterr().err
    assert named in err and err.count("\n") == 1 and err.startswith("lgp30 replay: error:")


@pytest.mark.parametrize(
    ("name", "content", "named"),
    [
        ("missing.mcap", None, "No such file or directory"),
        ("garbage.mcap", b"not mcap at all", "not an MCAP file"),
        ("notes.txt", b"hello", "neither an MCAP recording nor a python-can log"),
    ],
)
def test_unreadable_files_exit_2_with_one_line(tmp_path, capsys, name, content, named):
    path = tmp_path / name
    if content is not None:
        path.write_bytes(content)
    assert main(["replay", str(path)]) == 2
    err = capsys.readouterr().err
    assert named in err and str(path) in err and err.count("\n") == 1


def _wait_for_handler(proc: subprocess.Popen, signum: int, timeout_s: float = 30.0) -> None:
    """Wait until ``proc`` catches ``signum`` (Linux: its bit in /proc/PID/status SigCgt)."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline and proc.poll() is None:
        for line in Path(f"/proc/{proc.pid}/status").read_text().splitlines():
            if line.startswith("SigCgt:") and int(line.split()[1], 16) >> (signum - 1) & 1:
                return
        time.sleep(0.05)
    raise AssertionError(f"lgp30 replay did not install a handler for signal {signum} in {timeout_s} s")


@pytest.mark.skipif(not Path("/proc/self/status").exists(), reason="needs Linux /proc to see signal handlers")
@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_signal_stops_cleanly_with_the_count(tmp_path, build, signum):
    path = build.write_recording(tmp_path / "run.mcap", build.rig_like(2.0))
    proc = subprocess.Popen(
        [*LGP30, "replay", str(path), "--rate", "0.05", "--json"],  # 40 s of playing
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    _wait_for_handler(proc, signal.SIGTERM)  # installed with SIGINT's, once the replay begins
    time.sleep(0.5)
    proc.send_signal(signum)
    out, err = proc.communicate(timeout=10)
    assert proc.returncode == 0, err
    assert "interrupted" in err and "Traceback" not in err
    stats = json.loads(out)
    assert stats["interrupted"] and 0 < stats["sent"] < 2202
