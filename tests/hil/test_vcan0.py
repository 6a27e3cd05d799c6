"""Hardware-in-the-loop rehearsal on SocketCAN vcan0: emulator, logger, gateway and can-utils as processes.

Run inside vcanvm (one guest for the whole file, docs/hil.md). Each ``lgp30`` process is forked from
this interpreter and calls ``daq.cli.main``: a separate process with its own sockets, without paying
the 30-100 s an interpreter start and the imports cost under TCG. Timing tolerances are generous:
guest programs run 20-30 times slower than on the host.
"""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
import traceback
from pathlib import Path

import can
import numpy as np
import pytest

from bridge.bus import open_bus
from bridge.codec import default_codec
from bridge.dbc import cycle_time_ns, load_database
from daq.cli import build_parser, main
from daq.receiver import Receiver

pytestmark = pytest.mark.hil

CHANNEL = "vcan0"
SHM = Path("/dev/shm")


#: how long a child may take to start, run and end before the test calls it hung: generous, since a
#: fresh ``lgp30`` process imports its subcommand in a software-emulated guest (12-33 s idle, over
#: 60 s with the host loaded); a working run ends long before
HANG_GUARD_S = 240.0


class Cli:
    """``lgp30 ARGV`` in a forked child process; stdout and stderr go to files under ``folder``."""

    def __init__(self, folder: Path, name: str, *argv: str) -> None:
        self.argv = argv
        self.out, self.err = folder / f"{name}.out", folder / f"{name}.err"
        self.status: int | None = None
        pid = os.fork()
        if pid == 0:  # pragma: no cover - the child
            self._child()
        self.pid = pid

    def _child(self) -> None:
        code = 99
        try:
            sys.stdout = open(self.out, "w", buffering=1)  # noqa: SIM115 - the child's streams
            sys.stderr = open(self.err, "w", buffering=1)  # noqa: SIM115
            signal.signal(signal.SIGINT, signal.default_int_handler)
            code = main(list(self.argv))
        except BaseException:
            traceback.print_exc()
        finally:
            sys.stdout.flush()
            sys.stderr.flush()
            os._exit(code)

    def wait(self, timeout_s: float) -> int:
        """The exit status, waiting at most ``timeout_s`` (then the child is killed and the test fails)."""
        deadline = time.monotonic() + timeout_s
        while self.status is None:
            pid, status = os.waitpid(self.pid, os.WNOHANG)
            if pid:
                self.status = os.waitstatus_to_exitcode(status)
            elif time.monotonic() > deadline:
                os.kill(self.pid, signal.SIGKILL)
                os.waitpid(self.pid, 0)
                self.status = -9
                pytest.fail(f"lgp30 {' '.join(self.argv)} did not end in {timeout_s} s:\n{self.stderr()}")
            else:
                time.sleep(0.05)
        return self.status

    def interrupt(self, timeout_s: float = HANG_GUARD_S) -> int:
        """SIGINT, then the exit status."""
        os.kill(self.pid, signal.SIGINT)
        return self.wait(timeout_s)

    def kill(self) -> None:
        if self.status is None:
            os.kill(self.pid, signal.SIGKILL)
            os.waitpid(self.pid, 0)
            self.status = -9

    def stdout(self) -> str:
        return self.out.read_text() if self.out.exists() else ""

    def stderr(self) -> str:
        return self.err.read_text() if self.err.exists() else ""

    def wait_for(
        self, pattern: str, stream: str = "stderr", timeout_s: float = HANG_GUARD_S
    ) -> re.Match[str]:
        """The first match of ``pattern`` in the child's ``stream`` once it appears."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            match = re.search(pattern, getattr(self, stream)())
            if match:
                return match
            if os.waitpid(self.pid, os.WNOHANG)[0]:
                self.status = -1
                break
            time.sleep(0.05)
        pytest.fail(f"no {pattern!r} from lgp30 {' '.join(self.argv)}:\n{self.stderr()}")


@pytest.fixture(scope="module", autouse=True)
def subcommands_imported():
    """Import every subcommand here once, so that the forked children start at once."""
    build_parser()


def start_logger(folder: Path, name: str = "log", *extra: str) -> Cli:
    logger = Cli(folder, name, "log", "-i", "socketcan", "-c", CHANNEL, "--no-record", "--json", *extra)
    logger.wait_for(r"logging socketcan channel 'vcan0'")
    return logger


def logger_summary(logger: Cli) -> dict:
    """SIGINT the logger and read its summary JSON."""
    assert logger.interrupt() == 0, logger.stderr()
    return json.loads(logger.stdout().strip().splitlines()[-1])


def frames_sent(emulator: Cli) -> int:
    return int(re.search(r"lgp30 emulate: (\d+) frames sent, 0 refused", emulator.stderr()).group(1))


def candump_frames(path: Path) -> list[tuple[float, int, bytes]]:
    """(timestamp [s], ID, data) of each line of a ``candump -L`` log."""
    frames = []
    for line in path.read_text().splitlines():
        stamp, _, frame = line.split()
        ident, _, data = frame.partition("#")
        frames.append((float(stamp.strip("()")), int(ident, 16), bytes.fromhex(data)))
    return frames


def settle(logger: Cli, expected: int, timeout_s: float = 30.0) -> None:
    """Give the logger time to take ``expected`` frames off its socket (it processes them on SIGINT).

    A logger under TCG reads a few thousand frames a second; 1 ms a frame leaves it a wide margin,
    and at SIGINT it still takes what is left in the socket (``Receiver`` salvage).
    """
    time.sleep(min(timeout_s, 1.0 + expected / 1000))


def emulate_into_logger_and_candump(folder: Path, dump_path: Path, pace: str) -> tuple[int, dict, Cli]:
    """``lgp30 emulate PACE --duration 2`` on vcan0 into a logger and ``candump -L`` (to ``dump_path``);
    returns the frames the emulator sent, the logger's summary and the emulator."""
    logger = start_logger(folder)
    with open(dump_path, "w") as dump_file:
        dump = subprocess.Popen(["candump", "-L", "-r", str(32 << 20), CHANNEL], stdout=dump_file)
        try:
            time.sleep(0.5)
            emulator = Cli(
                folder, "emulate", "emulate", "-i", "socketcan", "-c", CHANNEL, pace, "--duration", "2"
            )
            assert emulator.wait(120) == 0, emulator.stderr()
            sent = frames_sent(emulator)
            settle(logger, sent)
        finally:
            dump.send_signal(signal.SIGINT)
            dump.wait(10)
    return sent, logger_summary(logger), emulator


@pytest.fixture(scope="module")
def fast_run(tmp_path_factory):
    """The emulator with --fast for 2 simulated s into a logger and ``candump -L``."""
    dump_path = SHM / "lgp30-hil-fast.log"
    sent, summary, _ = emulate_into_logger_and_candump(tmp_path_factory.mktemp("fast"), dump_path, "--fast")
    yield sent, summary, dump_path
    dump_path.unlink()


def test_frames_sent_equal_frames_logged(fast_run):
    sent, summary, _ = fast_run
    assert sent > 2000
    assert summary["frames_received"] == summary["frames_decoded"] == sent
    assert (summary["frames_rejected"], summary["queue_overflow"]) == (0, 0)
    assert (summary["bus_reconnects"], summary["bus_gaps"]) == (0, [])
    # frames_lost is not checked: SocketCAN stamps frames on arrival, and a --fast sender that stalls
    # for more than 8 cycles looks like 16 lost frames to the counter/time-gap rule (docs/bus.md)


def test_candump_sees_every_frame(fast_run):
    sent, _, dump_path = fast_run
    frames = candump_frames(dump_path)
    assert len(frames) == sent
    assert {ident for _, ident, _ in frames} == {m.frame_id for m in load_database().messages}


def test_canplayer_log_replays_into_the_logger(fast_run, tmp_path):
    sent, _, dump_path = fast_run
    logger = start_logger(tmp_path)
    subprocess.run(["canplayer", "-t", "-I", str(dump_path), f"{CHANNEL}={CHANNEL}"], check=True, timeout=120)
    settle(logger, sent)
    summary = logger_summary(logger)
    assert summary["frames_received"] == summary["frames_decoded"] == sent  # frames_lost: see the first test


def test_lgp30_replay_of_a_candump_log_into_the_logger(fast_run, tmp_path):
    sent, _, dump_path = fast_run
    logger = start_logger(tmp_path)
    replay = Cli(
        tmp_path, "replay", "replay", str(dump_path), "-i", "socketcan", "-c", CHANNEL, "--max", "--json"
    )
    assert replay.wait(180) == 0, replay.stderr()
    assert json.loads(replay.stdout().strip().splitlines()[-1])["sent"] == sent
    settle(logger, sent)
    summary = logger_summary(logger)
    assert summary["frames_received"] == summary["frames_decoded"] == sent


def test_cansend_frames_are_decoded_or_rejected_by_the_dbc(tmp_path):
    radar = default_codec()["RadarSpeed"]
    values = {"PulseCount": 1234, "PulseRate": 433.0, "LastEdgeAge": 0.001, "Quality": 90, "SignalValid": 1}
    payload = radar.encode({**values, "Counter": 3}).hex().upper()
    logger = start_logger(tmp_path)
    for frame in (f"{radar.frame_id:03X}#{payload}", "7FF#00", f"{radar.frame_id:03X}#00"):
        subprocess.run(["cansend", CHANNEL, frame], check=True, timeout=30)
    settle(logger, 3)
    summary = logger_summary(logger)
    assert (summary["frames_received"], summary["frames_decoded"]) == (3, 1)
    assert summary["rejected_by_reason"]["unknown_id"] == 1
    assert summary["rejected_by_reason"]["wrong_dlc"] == 1


def _ip_link(state: str) -> None:
    subprocess.run(["ip", "link", "set", CHANNEL, state], check=True, timeout=30)


def _cangen(count: int) -> None:
    subprocess.run(
        ["cangen", CHANNEL, "-g", "1", "-n", str(count), "-I", "7FF", "-L", "8", "-D", "i"],
        check=True,
        timeout=60,
    )


def test_logger_reconnects_after_the_interface_goes_down_and_up(tmp_path):
    logger = start_logger(tmp_path)
    try:
        _cangen(100)
        _ip_link("down")
        logger.wait_for(r"bus lost \(.*Network is down.*\); reconnecting")
        time.sleep(1.5)
    finally:
        _ip_link("up")
    back = logger.wait_for(r"bus back after ([\d.]+) s \(reconnect 1\)")
    _cangen(150)
    settle(logger, 250)
    summary = logger_summary(logger)
    assert summary["frames_received"] == 250  # before and after the gap
    assert summary["bus_reconnects"] == 1
    (gap,) = summary["bus_gaps"]
    assert gap["recovered"] and gap["attempts"] >= 1
    assert gap["duration_s"] == pytest.approx(float(back.group(1)), abs=1e-3)
    assert 1.5 <= gap["duration_s"] < 30


def test_frames_queued_before_the_interface_went_down_are_salvaged():
    """The kernel reports ENETDOWN once and keeps the queued frames: the receiver takes them all."""
    bus = open_bus("socketcan", CHANNEL)
    try:
        _cangen(20)
        _ip_link("down")
        try:
            receiver = Receiver(bus).start()  # no reopen: the first failure ends the thread
            deadline = time.monotonic() + 30
            while receiver.alive and time.monotonic() < deadline:
                time.sleep(0.05)
        finally:
            _ip_link("up")
    finally:
        bus.shutdown()
    assert "Network is down" in str(receiver.error)
    assert receiver.received == len(receiver.queue) == 20


@pytest.mark.parametrize("command", ["log", "emulate", "gateway"])
def test_no_such_interface_is_one_line_and_status_2(tmp_path, command):
    master, slave = os.openpty()  # a serial port the gateway opens before the bus
    extra = {"log": ["--no-record"], "emulate": ["--duration", "1"], "gateway": ["--port", os.ttyname(slave)]}
    try:
        cli = Cli(tmp_path, command, command, "-i", "socketcan", "-c", "vcan9", *extra[command])
        status = cli.wait(HANG_GUARD_S)
    finally:
        os.close(master)
        os.close(slave)
    assert status == 2
    assert cli.stderr().splitlines() == [
        f"lgp30 {command}: error: cannot open socketcan channel 'vcan9': no such device "
        "(create it, e.g. `ip link add dev vcan0 type vcan`) [[Errno 19] No such device]"
    ], cli.stderr()


@pytest.mark.parametrize("command", ["log", "emulate"])
def test_interface_down_is_one_line_and_status_2(tmp_path, command):
    extra = {"log": ["--no-record"], "emulate": ["--duration", "1"]}
    _ip_link("down")
    try:
        cli = Cli(tmp_path, command, command, "-i", "socketcan", "-c", CHANNEL, *extra[command])
        status = cli.wait(HANG_GUARD_S)
    finally:
        _ip_link("up")
    lines = [line for line in cli.stderr().splitlines() if "logging socketcan" not in line]
    assert status == 2
    assert len(lines) == 1 and lines[0].startswith(f"lgp30 {command}: error: cannot ")
    assert "interface is down" in lines[0], lines


def test_k3gn_on_a_pty_with_the_gateway_in_its_own_process(tmp_path):
    dump_path = SHM / "lgp30-hil-k3gn.log"
    logger = start_logger(tmp_path)
    with open(dump_path, "w") as dump_file:
        dump = subprocess.Popen(["candump", "-L", CHANNEL + ",130:7FE"], stdout=dump_file)
        emulator = Cli(
            tmp_path, "emulate", "emulate", "-i", "socketcan", "-c", CHANNEL, "--k3gn-pty", "--duration", "4"
        )
        try:
            device = emulator.wait_for(r"^(/dev/\S+)$", "stdout").group(1)
            gateway = Cli(tmp_path, "gateway", "gateway", "--port", device, "-i", "socketcan", "-c", CHANNEL)
            assert emulator.wait(120) == 0, emulator.stderr()
            time.sleep(1.0)  # the port has vanished: the gateway keeps polling and counts the loss
            assert gateway.interrupt() == 0, gateway.stderr()
        finally:
            dump.send_signal(signal.SIGINT)
            dump.wait(10)
            emulator.kill()
    emulated = frames_sent(emulator)
    gateway_line = re.search(
        r"(\d+) polls, (\d+) timeouts, (\d+) protocol errors, (\d+) reconnects, (\d+) frames sent",
        gateway.stderr(),
    )
    polls, timeouts, errors, _, gateway_sent = map(int, gateway_line.groups())
    settle(logger, emulated + gateway_sent)
    summary = logger_summary(logger)
    assert summary["frames_received"] == summary["frames_decoded"] == emulated + gateway_sent
    k3gn_frames = candump_frames(dump_path)
    dump_path.unlink()
    assert len(k3gn_frames) == gateway_sent  # the rig sent no K3GN frame
    display = default_codec()["K3GNDisplay"]
    frames = [f for f in k3gn_frames if f[1] == display.frame_id]
    db = load_database()
    statuses = [db.decode_message(display.frame_id, data)["CommsStatus"] for _, _, data in frames]
    ok = sum(1 for s in statuses if str(s) == "OK" or s == 0)
    assert polls >= 10 and ok >= polls // 2, (statuses, gateway.stderr())
    assert timeouts + errors <= polls - ok + 1
    assert any(str(s) in ("PortLost", "Stale") or s in (6, 7) for s in statuses[-3:])


@pytest.mark.slow
def test_realtime_cycle_times_reported(tmp_path, capsys):
    """Real time: every frame logged, each message's share as its DBC cycle says; jitter printed.

    The cycle-time errors are reported, not asserted: under TCG the rig cannot keep real time.
    """
    dump_path = SHM / "lgp30-hil-rt.log"
    sent, summary, emulator = emulate_into_logger_and_candump(tmp_path, dump_path, "--realtime")
    assert summary["frames_received"] == sent
    frames = candump_frames(dump_path)
    dump_path.unlink()
    report = []
    for message in load_database().messages:
        stamps = np.array([t for t, ident, _ in frames if ident == message.frame_id])
        cycle_ms = cycle_time_ns(message) / 1e6
        assert stamps.size == 2000 // cycle_ms  # every cycle from one cycle after t = 0 to 2 s
        if stamps.size > 2:
            p50, p99 = np.percentile(np.diff(stamps) * 1e3 - cycle_ms, [50, 99])
            report.append(
                f"{message.name} {cycle_ms:g} ms: n {stamps.size}, error p50 {p50:+.3f}, p99 {p99:+.3f} ms"
            )
    with capsys.disabled():  # pytest's capture file is unlinked, which a 9p /tmp does not survive
        print("\nHIL cycle-time error (candump -L stamps): " + "; ".join(report))
        print(emulator.stderr().strip())


def test_socketcan_vcan0_round_trip():
    """The basic path under everything else here: one frame from one socket to another."""
    sender, receiver = open_bus("socketcan", CHANNEL), open_bus("socketcan", CHANNEL)
    try:
        sender.send(can.Message(arbitration_id=0x120, data=bytes(range(8)), is_extended_id=False))
        received = receiver.recv(5.0)
        assert received is not None and bytes(received.data) == bytes(range(8))
    finally:
        sender.shutdown()
        receiver.shutdown()
