"""R2: the K3GN servers under random and mutated frames, and the gateway through port faults.

The servers must answer a valid frame after any garbage (CompoWay/F: a frame starts at STX; Modbus
RTU: a frame ends at the 3.5-character silence), never raise and never take long. The gateway must
report every failed poll by its cause, count it, and read fresh values again once the fault clears.
"""

from __future__ import annotations

import numpy as np
import pytest
import serial
from reliability_harness import serial_inputs

from bridge.k3gn_gateway import CommsStatus, K3GNGateway
from sensors.k3gn import (
    CompowayFServer,
    K3GNMeter,
    K3GNServices,
    LoopbackPort,
    ModbusServer,
    load_config,
    make_server,
)
from sensors.k3gn.compowayf import encode_command, encode_read
from sensors.k3gn.modbus import encode_read_holding, with_crc

CONFIG = load_config()
CI_CHUNKS = 20_000
ECHO = encode_command(1, "0801", "ABC")
ECHO_REPLY = b"\x0201000008010000ABC\x03\x4b"
MODBUS_ECHO = with_crc(bytes.fromhex("01 08 00 00 12 34"))
COMPOWAY_FRAMES = [encode_read(1, 0xC0, 0x0001, 2), encode_command(1, "0503"), ECHO]
MODBUS_FRAMES = [encode_read_holding(1, 0x0002, 4), with_crc(bytes.fromhex("01 06 00 00 00 01")), MODBUS_ECHO]


def _services() -> K3GNServices:
    meter = K3GNMeter(CONFIG)
    for k in range(300):
        meter.update(k * 1_000_000, 12e-3)
    return K3GNServices(meter)


def test_compoway_server_answers_a_valid_frame_after_every_garbage_chunk():
    server = CompowayFServer(_services(), 1)
    for chunk in serial_inputs(np.random.default_rng(1), COMPOWAY_FRAMES, CI_CHUNKS):
        server.feed(chunk)  # the slowest feed is the campaign's figure (bench/reliability_campaign.py)
        # an unfinished frame may take the first STX as its BCC; the second echo is always answered
        assert server.feed(ECHO + ECHO).endswith(ECHO_REPLY)


def test_modbus_server_answers_a_valid_frame_after_every_garbage_chunk_and_the_gap():
    server = ModbusServer(_services(), 1)
    for chunk in serial_inputs(np.random.default_rng(2), MODBUS_FRAMES, CI_CHUNKS):
        server.feed(chunk)
        server.silence()
        assert server.feed(MODBUS_ECHO) + server.silence() == MODBUS_ECHO


FAULT_STATUS = {
    "drop": {CommsStatus.TIMEOUT},
    "stall": {CommsStatus.TIMEOUT},
    "garbage": {CommsStatus.GARBAGE, CommsStatus.CHECKSUM_ERROR},
    "corrupt": {CommsStatus.CHECKSUM_ERROR},
    "vanish": {CommsStatus.PORT_LOST},
}


@pytest.mark.parametrize("protocol", ["compoway", "modbus"])
def test_gateway_counts_every_fault_and_recovers_after_each(protocol):
    rng = np.random.default_rng(3)
    meter = K3GNMeter(CONFIG)
    port = LoopbackPort(make_server(K3GNServices(meter), protocol, 1), rng=rng)
    active: list[str] = []

    def reopen() -> LoopbackPort:
        if "vanish" in active:
            raise serial.SerialException("adapter still unplugged")
        port.is_open = True
        return port

    gateway = K3GNGateway(port, protocol, 1, config=CONFIG, port_factory=reopen, stale_after_polls=10**9)
    expected = {"timeouts": 0, "protocol_errors": 0, "reconnects": 0}
    t_ns, vanished = 0, False
    for _ in range(600):
        fault = [None, *FAULT_STATUS][int(rng.integers(0, 6))]
        for _ in range(int(rng.integers(1, 4))):
            for _ in range(50):  # 50 ms of a changing input between polls
                meter.update(t_ns, 10e-3 + 5e-3 * np.sin(t_ns / 1e9))
                t_ns += 1_000_000
            active[:] = [fault] if fault else []
            for name in FAULT_STATUS:
                port.inject(name, name == fault)
            reading = gateway.poll()
            expected["reconnects"] += vanished and fault != "vanish"  # reopened on the next poll
            vanished = fault == "vanish"
            if fault is None:
                assert reading.comms_status == CommsStatus.OK
                assert reading.present_value == meter.present_value  # fresh, not the held value
            else:
                assert CommsStatus(reading.comms_status) in FAULT_STATUS[fault], fault
                expected["timeouts"] += fault in ("drop", "stall")
                expected["protocol_errors"] += fault in ("garbage", "corrupt")
    stats = gateway.stats
    assert (stats.timeouts, stats.protocol_errors, stats.reconnects) == tuple(expected.values())
    assert all(v > 10 for v in expected.values()), expected
