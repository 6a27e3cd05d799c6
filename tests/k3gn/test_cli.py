"""``lgp30 k3gn`` in another process, talked to over its pseudo-terminal with pyserial."""

from __future__ import annotations

import signal
import subprocess

import pytest
import serial
from lgp30_cli import LGP30

from bridge.k3gn_gateway import CommsStatus, K3GNGateway
from daq.cli import main
from sensors.k3gn.modbus import encode_read_holding, with_crc

READ_PV = b"\x02010000101C00002000001\x03\x42"
PV_123 = b"\x02010000010100000000007B\x03\x77"
#: reply timeout of the test's serial client: generous, as a loaded machine may be slow to answer [s]
REPLY_TIMEOUT_S = 2.0


def start(*options: str) -> tuple[subprocess.Popen, str]:
    proc = subprocess.Popen(
        [*LGP30, "k3gn", *options], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    return proc, proc.stdout.readline().strip()


def ask_until(port: serial.Serial, request: bytes, expected: bytes) -> int:
    """Send ``request`` until the reply is ``expected`` (a readiness check: the meter's first display
    refresh, 100 ms after start, has shown the value); the number of requests sent."""
    for requests in range(1, 101):
        port.write(request)
        reply = port.read(len(expected))
        assert len(reply) == len(expected), reply
        if reply == expected:
            return requests
    raise AssertionError(f"no {expected!r} after 100 requests, last reply {reply!r}")


def stop(proc: subprocess.Popen) -> str:
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=10)
    assert proc.returncode == 0
    return err


def test_compoway_read_pv_over_the_pty():
    proc, path = start("--speed-kmh", "12.3")
    try:
        assert path.startswith("/dev/")
        # open with the gateway's timeout: a pty refuses a later reconfiguration of 7E2 (docs/k3gn.md)
        with serial.Serial(path, 9600, bytesize=7, parity="E", stopbits=2, timeout=REPLY_TIMEOUT_S) as port:
            requests = ask_until(port, READ_PV, PV_123)
            gateway = K3GNGateway(port, timeout_s=REPLY_TIMEOUT_S)
            reading = gateway.poll()
            assert (reading.comms_status, reading.present_value, reading.comp_pass) == (
                CommsStatus.OK,
                123,
                1,
            )
    finally:
        err = stop(proc)
    assert f"served {requests + 2} requests, rejected 0" in err  # the gateway's poll reads 2 areas


def test_modbus_read_pv_over_the_pty():
    proc, path = start("--protocol", "modbus", "--unit", "5", "--speed-kmh", "20")
    try:
        with serial.Serial(path, 9600, bytesize=8, parity="E", stopbits=1, timeout=REPLY_TIMEOUT_S) as port:
            pv_200 = with_crc(bytes.fromhex("05 03 04 00 00 00 C8"))
            requests = ask_until(port, encode_read_holding(5, 0x0004, 2), pv_200)
            port.write(with_crc(bytes.fromhex("05 2B 0E 01 00")))  # answered after the 3.5-character gap
            assert port.read(5) == with_crc(bytes.fromhex("05 AB 01"))
    finally:
        err = stop(proc)
    assert f"modbus unit 5: served {requests} requests, rejected 1 (exception 1)" in err


def test_sigint_also_ends_with_status_0():
    proc, _ = start()
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=10)
    assert proc.returncode == 0 and "served 0 requests" in err


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["k3gn", "--protocol", "modbus", "--unit", "0"], "--unit = 0"),
        (["k3gn", "--speed-kmh", "-3"], "argument --speed-kmh: '-3': must be >= 0 km/h"),
        (["k3gn", "--baud", "1e9"], "argument --baud: '1e9': not an integer"),
        (["k3gn", "--baud", "1000000"], "argument --baud: '1000000': must be <= 115200 bit/s"),
        (["k3gn", "--config", "/nonexistent/k3gn.toml"], "/nonexistent/k3gn.toml"),
    ],
)
def test_bad_options_exit_2_with_one_line(capsys, argv, message):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1
