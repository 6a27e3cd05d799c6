"""The python-can plug-ins: can.Logger/can.logger write our MCAP, can.LogReader/can.player read it."""

from __future__ import annotations

import os
import select
import signal
import subprocess
import sys
import time
from importlib.metadata import entry_points
from pathlib import Path
from typing import BinaryIO

import can
import can.io.logger
import can.io.player
import can.logger
import can.player
import pytest

from daq.canio import MCAPReader, MCAPWriter
from daq.mcapio import RecordingReader
from model.errors import ParameterError

DBC = Path(__file__).resolve().parents[2] / "bridge" / "lgp30.dbc"


def _installed(group: str) -> bool:
    return any(
        ep.name == ".mcap" and ep.value == f"daq.canio:MCAP{group.split('_')[-1].title()}"
        for ep in entry_points(group=group)
    )


@pytest.fixture
def registered(monkeypatch):
    """``.mcap`` in python-can's suffix tables, as the entry points put it there once installed."""
    monkeypatch.setitem(can.io.logger.MESSAGE_WRITERS, ".mcap", MCAPWriter)
    monkeypatch.setitem(can.io.player.MESSAGE_READERS, ".mcap", MCAPReader)


def _messages(build, seconds: float = 0.05) -> list[can.Message]:
    batch = build.concat(
        build.rig_like(seconds), build.odd_frames(build.T0_NS + round(seconds * 1e9) + 1_000_000)
    )
    return build.as_messages(batch)


def test_writer_records_what_our_reader_reads(tmp_path, build):
    messages = _messages(build)
    writer = MCAPWriter(tmp_path / "x.mcap", channel="vcan0", dbc=DBC)
    for message in messages:
        writer.on_message_received(message)
    writer.on_message_received(can.Message(is_fd=True, data=bytes(12), timestamp=messages[-1].timestamp))
    writer.stop()
    assert writer.frames_too_long == 1
    with RecordingReader(tmp_path / "x.mcap") as reader:
        assert reader.channels == ["/can/vcan0"]
        assert reader.report.complete
        assert len(reader.read_topic("/decoded/TorqueBridge")["log_time"]) == 50
    read = build.as_tuples(list(MCAPReader(tmp_path / "x.mcap")))
    assert [row[1:] for row in read] == [row[1:] for row in build.as_tuples(messages)]
    assert [row[0] for row in read] == pytest.approx([m.timestamp for m in messages], abs=1e-6)


def test_writer_refuses_append_and_unknown_options(tmp_path):
    with pytest.raises(ParameterError, match="append=True"):
        MCAPWriter(tmp_path / "a.mcap", append=True)
    with pytest.raises(ParameterError, match="'colour'"):
        MCAPWriter(tmp_path / "b.mcap", colour="red")


def test_can_logger_main_writes_a_recording(tmp_path, build, monkeypatch, registered):
    """python-can's own logger loop (bus.recv until Ctrl-C, then logger.stop()) with our writer."""
    messages = _messages(build)

    class ScriptedBus:
        channel_info = "scripted"

        def __init__(self):
            self.pending = list(messages)

        def recv(self, timeout=None):
            if not self.pending:
                raise KeyboardInterrupt
            return self.pending.pop(0)

        def shutdown(self):
            pass

    path = tmp_path / "logged.mcap"
    monkeypatch.setattr(can.logger, "create_bus_from_namespace", lambda namespace: ScriptedBus())
    monkeypatch.setattr(sys, "argv", ["can.logger", "-f", str(path)])
    can.logger.main()
    assert isinstance(can.Logger(tmp_path / "other.mcap"), MCAPWriter)
    with RecordingReader(path) as reader:
        frames = list(reader.iter_frames())
        assert reader.report.complete
    assert sum(len(b) for b in frames) == len(messages)


def test_can_player_main_plays_our_recording(tmp_path, build, collector, monkeypatch, registered):
    messages = _messages(build, 0.1)
    with can.Logger(tmp_path / "run.mcap") as writer:
        for message in messages:
            writer.on_message_received(message)
    bus = collector(preserve_timestamps=True)
    monkeypatch.setattr(can.player, "create_bus_from_namespace", lambda namespace: bus.sender)
    monkeypatch.setattr(sys, "argv", ["can.player", "--error-frames", str(tmp_path / "run.mcap")])
    started = time.perf_counter()
    can.player.main()
    assert time.perf_counter() - started > 0.09  # MessageSync kept the recorded 0.1 s
    received = bus.drain()
    assert [(m.arbitration_id, bytes(m.data)) for m in received] == [
        (m.arbitration_id, bytes(m.data)) for m in messages
    ]
    for got, sent in zip(received, messages, strict=True):  # recorded as integer ns: within 1 us
        assert got.timestamp == pytest.approx(sent.timestamp, abs=1e-6)
    assert isinstance(can.LogReader(tmp_path / "run.mcap"), MCAPReader)


#: the entry points proposed for pyproject.toml, in a dist-info's entry_points.txt form
ENTRY_POINTS = """[can.io.message_reader]
.mcap = daq.canio:MCAPReader

[can.io.message_writer]
.mcap = daq.canio:MCAPWriter
"""


def _line_starting(stream: BinaryIO, prefix: bytes, timeout_s: float) -> bytes | None:
    """The first line of ``stream`` (a child's pipe) that starts with ``prefix``, or None when the
    stream ends or ``timeout_s`` passes first."""
    deadline = time.monotonic() + timeout_s
    pending = b""
    while (left := deadline - time.monotonic()) > 0:
        if not select.select([stream], [], [], left)[0]:
            return None
        chunk = stream.read1()
        if not chunk:
            return None
        pending += chunk
        *lines, pending = pending.split(b"\n")
        for line in lines:
            if line.startswith(prefix):
                return line
    return None


def _waits_on_a_lock(pid: int, timeout_s: float) -> bool:
    """Whether process ``pid`` comes to sleep on a futex (a receive with a timeout: python-can's
    virtual bus waits on a queue) twice in a row 50 ms apart, within ``timeout_s``. The kernel's
    name of that wait differs by version (``futex_wait_queue``, ``__futex_wait`` ...)."""
    deadline, in_a_row = time.monotonic() + timeout_s, 0
    while time.monotonic() < deadline and in_a_row < 2:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(") ", 1)[1].split()[0]
        waiting = state == "S" and "futex" in Path(f"/proc/{pid}/wchan").read_text()
        in_a_row = in_a_row + 1 if waiting else 0
        time.sleep(0.05)
    return in_a_row == 2


def _python_m_can_round_trip(tmp_path, build, env=None) -> None:
    """``python -m can.player`` plays our file; ``python -m can.logger -f x.mcap`` closes one on Ctrl-C."""
    path = tmp_path / "run.mcap"
    with MCAPWriter(path) as writer:
        for message in _messages(build):
            writer.on_message_received(message)
    played = subprocess.run(
        [sys.executable, "-m", "can.player", "-v", "-i", "virtual", "--error-frames", str(path)],
        capture_output=True,
        text=True,
        timeout=60,
        env=env,
    )
    assert played.returncode == 0, played.stderr
    assert played.stdout.count("ID:") == len(_messages(build))
    logged = tmp_path / "logged.mcap"
    proc = subprocess.Popen(
        [sys.executable, "-m", "can.logger", "-i", "virtual", "-f", str(logged)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        env={**(os.environ if env is None else env), "PYTHONUNBUFFERED": "1"},  # its lines as printed
    )
    # ready: can.logger has made its writer (ours, which opens its file at the first frame, and none
    # comes here) and waits for a frame; it prints "Started" before it loads the writer
    try:
        assert _line_starting(proc.stdout, b"Can Logger (Started on", timeout_s=60), proc.stderr.read1()
        assert _waits_on_a_lock(proc.pid, timeout_s=60), "python -m can.logger never waited for a frame"
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=10)
    finally:
        if proc.poll() is None:  # a failed test leaves no logger behind
            proc.kill()
            proc.wait()
    assert proc.returncode == 0, err
    with RecordingReader(logged) as reader:  # closed properly: summary written, no frames
        assert list(reader.iter_frames()) == [] and reader.report.complete


def test_proposed_entry_points_are_found_by_python_can(tmp_path, build):
    """The lines for pyproject.toml, installed as a bare dist-info on PYTHONPATH of the subprocesses."""
    dist = tmp_path / "site" / "lgp30_canio_probe-0.dist-info"
    dist.mkdir(parents=True)
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: lgp30-canio-probe\nVersion: 0\n")
    (dist / "entry_points.txt").write_text(ENTRY_POINTS)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(dist.parent), *sys.path[1:]])}
    _python_m_can_round_trip(tmp_path, build, env)


@pytest.mark.skipif(
    not (_installed("can.io.message_reader") and _installed("can.io.message_writer")),
    reason="the .mcap entry points are not installed (pyproject.toml lines pending, then pip install -e .)",
)
def test_python_m_can_logger_and_player_use_the_installed_entry_points(tmp_path, build):
    _python_m_can_round_trip(tmp_path, build)
