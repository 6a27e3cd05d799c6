"""The K3GN on a pty (``lgp30 emulate --k3gn-pty``) and ``lgp30 gateway`` onto a virtual bus."""

from __future__ import annotations

import re
import signal
import subprocess
import threading

import serial
from lgp30_cli import LGP30

from bridge.bus import open_bus
from bridge.dbc import load_database
from bridge.k3gn_gateway import CommsStatus, K3GNGateway
from bridge.publisher import Publisher
from bridge.rig import GATEWAY_MESSAGES, Rig
from daq.cli import main
from daq.cli.emulate import serve_k3gn_on_pty
from model.scenario import load_scenario


def test_rig_meter_served_on_a_pty_and_no_gateway_messages_from_the_rig():
    bus = open_bus("virtual", "k3gn-pty-rig")
    try:
        rig = Rig(load_scenario("26kn-15pct-12kmh"), Publisher(bus, realtime=False), serve_gateway=False)
        for _ in range(300):  # 0.3 s: the display has refreshed
            rig.step()
        with serve_k3gn_on_pty(rig, "compoway") as device:
            assert not set(GATEWAY_MESSAGES) & set(rig.schedule.cycle_ns)
            with serial.Serial(device, 9600, bytesize=7, parity="E", stopbits=2, timeout=0.5) as port:
                reading = K3GNGateway(port, timeout_s=0.5).poll()
        assert reading.comms_status == CommsStatus.OK
        assert reading.present_value == rig.meter.present_value
        assert reading.decimal_point == rig.meter.decimal_point
    finally:
        bus.shutdown()


def test_gateway_polls_a_k3gn_pty_at_the_dbc_cycle_onto_the_bus(capsys):
    server = subprocess.Popen(
        [*LGP30, "k3gn", "--speed-kmh", "12.3"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    listener = open_bus("virtual", "gateway-cli")
    frames = []
    done = threading.Event()

    def collect() -> None:
        while not done.is_set():
            message = listener.recv(0.05)
            if message is not None:
                frames.append(message)

    thread = threading.Thread(target=collect)
    try:
        device = server.stdout.readline().strip()
        thread.start()
        status = main(
            ["gateway", "--port", device, "-c", "gateway-cli", "--duration", "1.05", "--timeout", "0.5"]
        )
    finally:
        done.set()
        thread.join()
        listener.shutdown()
        server.send_signal(signal.SIGTERM)
        server.communicate(timeout=10)
    assert status == 0
    db = load_database()
    display = [db.decode_message(m.arbitration_id, m.data) for m in frames if m.arbitration_id == 0x130]
    stats = [db.decode_message(m.arbitration_id, m.data) for m in frames if m.arbitration_id == 0x131]
    err = capsys.readouterr().err
    summary = re.search(
        r"(\d+) polls, (\d+) timeouts, (\d+) protocol errors.* (\d+) frames sent, (\d+) cycles", err
    )
    assert summary and f"compoway unit 1 on {device}:" in err, err
    polls, timeouts, errors, sent, skipped = map(int, summary.groups())
    # ticks every 0.1 s for t = 0 ... 1.0 s, stats at t = 0 and 1 s; a loaded machine may skip a tick
    # that started after the next one was due (counted), never more than it reports
    assert len(display) == polls == 11 - skipped and len(display) + len(stats) == sent
    assert len(stats) == 2 or (len(stats) == 1 and skipped > 0)
    assert [d["Counter"] for d in display] == list(range(len(display)))
    # a reading before the meter's first display refresh says "no measurement" (status bit 0)
    good = [d for d in display if d["CommsStatus"] == "OK" and not int(d["MeterStatus"]) & 1]
    assert len(good) >= len(display) - 2 - timeouts - errors
    assert {d["PresentValue"] for d in good} == {123} and good[0]["CompPass"] == 1
    assert stats[0]["Polls"] == 1 and stats[-1]["Reconnects"] == 0  # after that tick's poll
    if len(stats) == 2:
        assert stats[1]["Polls"] == polls


def test_gateway_port_that_does_not_open_is_one_line_and_status_2(capsys):
    assert main(["gateway", "--port", "/dev/nonexistent-k3gn", "-c", "gw-missing"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("lgp30 gateway: error: --port '/dev/nonexistent-k3gn': cannot open: ")
    assert err.count("\n") == 1
