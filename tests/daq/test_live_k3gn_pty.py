"""The K3GN on a pty (``lgp30 emulate --k3gn-pty``) and ``lgp30 gateway`` onto a virtual bus."""

from __future__ import annotations

import signal
import subprocess
import threading
from pathlib import Path

import serial

from bridge.bus import open_bus
from bridge.dbc import load_database
from bridge.k3gn_gateway import CommsStatus, K3GNGateway
from bridge.publisher import Publisher
from bridge.rig import GATEWAY_MESSAGES, Rig
from daq.cli import main
from daq.cli.emulate import serve_k3gn_on_pty
from model.scenario import load_scenario

LGP30 = str(Path(__file__).resolve().parents[2] / ".venv" / "bin" / "lgp30")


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
        [LGP30, "k3gn", "--speed-kmh", "12.3"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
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
    assert len(display) == 11 and len(stats) == 2  # t = 0, 0.1 ... 1.0 s; t = 0, 1 s
    assert [d["Counter"] for d in display] == list(range(11))
    # a reading before the meter's first display refresh says "no measurement" (status bit 0)
    good = [d for d in display if d["CommsStatus"] == "OK" and not int(d["MeterStatus"]) & 1]
    assert len(good) >= 9 and {d["PresentValue"] for d in good} == {123} and good[0]["CompPass"] == 1
    assert [s["Polls"] for s in stats] == [1, 11] and stats[-1]["Reconnects"] == 0  # after that tick's poll
    err = capsys.readouterr().err
    assert f"compoway unit 1 on {device}: 11 polls" in err and "13 frames sent, 0 cycles skipped" in err


def test_gateway_port_that_does_not_open_is_one_line_and_status_2(capsys):
    assert main(["gateway", "--port", "/dev/nonexistent-k3gn", "-c", "gw-missing"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("lgp30 gateway: error: --port '/dev/nonexistent-k3gn': cannot open: ")
    assert err.count("\n") == 1
