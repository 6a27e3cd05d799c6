"""Modbus RTU server against the worked frames of instruments.md 1.10 and hand-built requests."""

from __future__ import annotations

import pytest

from sensors.k3gn import K3GNMeter, K3GNServices, ModbusServer
from sensors.k3gn.codes import EndCode
from sensors.k3gn.modbus import crc16, crc_ok, with_crc

WORKED = {
    "read_2byte": bytes.fromhex("01 03 20 00 00 01 8F CA"),
    "reply_2byte": bytes.fromhex("01 03 02 03 E8 B8 FA"),
    "read_4byte": bytes.fromhex("01 03 00 00 00 02 C4 0B"),
    "reply_4byte": bytes.fromhex("01 03 04 00 00 03 E8 FA 8D"),
    "stop": bytes.fromhex("01 06 00 00 01 01 49 9A"),
}
PV_AT_C0_0000 = {
    "variables": [
        {"name": "present_value", "type": 0xC0, "address": 0, "access": "r", "area": 0},
        {"name": "status", "type": 0xC0, "address": 1, "access": "r", "area": 0},
        {"name": "comparator_high", "type": 0xC1, "address": 0, "access": "rw", "area": 0},
        {"name": "comparator_low", "type": 0xC1, "address": 1, "access": "rw", "area": 0},
        {"name": "decimal_point", "type": 0xC4, "address": 0x0D, "access": "rw", "area": 1},
    ]
}


@pytest.mark.parametrize("name", sorted(WORKED))
def test_crc_of_the_worked_frames(name):
    frame = WORKED[name]
    assert crc_ok(frame)
    assert crc16(frame[:-2]).to_bytes(2, "little") == frame[-2:]


@pytest.fixture
def e5_like(h) -> ModbusServer:
    """A pluggable map with PV at C0/0000 (register 0000h, as on the E5CN) showing 100.0."""
    cfg = h.custom_config(scaling={"display_2": 200.0}, variable_map=PV_AT_C0_0000)
    meter = K3GNMeter(cfg)
    h.drive(meter, h.input_for(cfg, 100.0))
    return ModbusServer(K3GNServices(meter), 1)


@pytest.fixture
def server(services) -> ModbusServer:
    return ModbusServer(services, 1)


def test_read_pv_4byte_mode_worked_frame(e5_like):
    assert e5_like.feed(WORKED["read_4byte"]) == WORKED["reply_4byte"]
    assert e5_like.served == 1


def test_2byte_mode_register_is_not_mapped(e5_like):
    assert e5_like.feed(WORKED["read_2byte"]) == with_crc(bytes.fromhex("01 83 02"))


def test_operation_command_register_0000(server):
    # "stop" of the E5CN is K3HB code 01 (reset) with related info 01: a parameter error -> exception 03
    assert server.feed(WORKED["stop"]) == with_crc(bytes.fromhex("01 86 03"))
    on = with_crc(bytes.fromhex("01 06 00 00 00 01"))
    assert server.feed(on) == on
    assert server.services.comms_writing


def test_read_status_and_pv_of_the_k3hb_proxy_map(server, config):
    # C0/0001..0002 -> registers 0002h..0005h; status has PASS (bit 9), PV 123
    request = with_crc(bytes.fromhex("01 03 00 02 00 04"))
    assert server.feed(request) == with_crc(bytes.fromhex("01 03 08 00 00 02 00 00 00 00 7B"))


def test_write_multiple_then_read_back(server):
    server.feed(with_crc(bytes.fromhex("01 06 00 00 00 01")))
    request = with_crc(bytes.fromhex("01 10 01 00 00 04 08 00 00 00 78 FF FF FF F6"))
    assert server.feed(request) == with_crc(bytes.fromhex("01 10 01 00 00 04"))
    assert server.feed(with_crc(bytes.fromhex("01 03 01 00 00 04"))) == with_crc(
        bytes.fromhex("01 03 08 00 00 00 78 FF FF FF F6")
    )


@pytest.mark.parametrize(
    ("request_hex", "reply_hex"),
    [
        ("01 03 00 02 00 03", "01 83 02"),  # odd register count
        ("01 03 00 03 00 02", "01 83 02"),  # not the start of a variable
        ("01 03 00 00 00 34", "01 83 02"),  # 26 elements: end address beyond the map (1104)
        ("01 06 00 04 00 01", "01 86 02"),  # 06 only at the operation register
        ("01 06 00 00 00 01", "01 06 00 00 00 01"),
        ("01 10 00 04 00 02 04 00 00 00 01", "01 90 04"),  # C0 is read-only (3003)
        ("01 10 01 00 00 02 04 00 01 86 A0", "01 90 03"),  # 100000 out of range (1100)
        ("01 10 01 00 00 02 03 00 00 00", "01 90 03"),  # byte count 3 for 2 registers
        ("01 08 00 00 12 34", "01 08 00 00 12 34"),  # echoback
        ("01 08 00 01 12 34", "01 88 03"),  # another diagnostics sub-function
    ],
)
def test_requests_and_exceptions(server, request_hex, reply_hex):
    server.feed(with_crc(bytes.fromhex("01 06 00 00 00 01")))  # comms writing on
    assert server.feed(with_crc(bytes.fromhex(request_hex))) == with_crc(bytes.fromhex(reply_hex))


def test_unknown_function_is_answered_at_the_frame_gap(server):
    request = with_crc(bytes.fromhex("01 2B 0E 01 00"))
    assert server.feed(request) == b""
    assert server.silence() == with_crc(bytes.fromhex("01 AB 01"))


def test_bad_crc_gets_no_answer_and_discards_until_the_gap(server):
    good = with_crc(bytes.fromhex("01 08 00 00 AB CD"))
    bad = good[:-1] + bytes([good[-1] ^ 1])
    assert server.feed(bad + good) == b""
    assert server.silence() == b""
    assert server.feed(good) == good
    assert server.rejected == {"crc": 1}


def test_broadcast_and_other_units_get_no_answer(server, meter):
    assert server.feed(with_crc(bytes.fromhex("00 06 00 00 00 01"))) == b""
    assert server.services.comms_writing
    assert server.feed(with_crc(bytes.fromhex("02 08 00 00 12 34"))) == b""
    assert server.ignored == 1


def test_line_error_discards_the_frame(server):
    frame = with_crc(bytes.fromhex("01 08 00 00 12 34"))
    server.feed(frame[:3])
    server.line_error(EndCode.PARITY)
    assert server.feed(frame[3:]) == b"" and server.silence() == b""
    assert server.feed(frame) == frame


def test_too_short_and_too_long_frames(server):
    assert server.feed(b"\x01\x2b") == b"" and server.silence() == b""
    assert server.feed(bytes([1, 0x2B]) + bytes(300)) == b"" and server.silence() == b""
    assert server.rejected == {"too_short": 1, "too_long": 1}


def test_software_reset_gets_no_reply(server):
    server.feed(with_crc(bytes.fromhex("01 06 00 00 00 01")))
    assert server.feed(with_crc(bytes.fromhex("01 06 00 00 06 00"))) == b""
    assert not server.services.comms_writing
