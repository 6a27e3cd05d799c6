"""The K3GN gateway against LoopbackPort, with injected faults, and its fit to the DBC."""

from __future__ import annotations

import re
from pathlib import Path

import cantools
import pytest
import serial

from bridge.k3gn_gateway import CommsStatus, K3GNGateway, K3GNGatewayStats, K3GNReading
from model.errors import ParameterError
from sensors.k3gn import K3GNMeter, K3GNServices, LoopbackPort, make_server
from sensors.k3gn.compowayf import bcc

DBC = Path(__file__).resolve().parents[2] / "bridge" / "lgp30.dbc"
PROTOCOLS = ("compoway", "modbus")


def rig(meter: K3GNMeter, protocol: str, **gateway_kwargs):
    server = make_server(K3GNServices(meter), protocol, 1)
    port = LoopbackPort(server)
    return K3GNGateway(port, protocol, 1, config=meter.config, **gateway_kwargs), port, server


@pytest.mark.parametrize("protocol", PROTOCOLS)
def test_good_poll_reads_pv_decimal_point_comparators_and_status(meter, protocol):
    gateway, _, _ = rig(meter, protocol)
    assert gateway.poll() == K3GNReading(
        present_value=123, decimal_point=1, comp_h=0, comp_pass=1, comp_l=0, comms_status=0, meter_status=0
    )
    assert gateway.stats == K3GNGatewayStats(polls=1, timeouts=0, protocol_errors=0, reconnects=0)


@pytest.mark.parametrize("protocol", PROTOCOLS)
def test_high_speed_sets_comp_h(meter, protocol, h, config):
    h.drive(meter, h.input_for(config, 22.0), start_ns=300_000_000)
    reading = rig(meter, protocol)[0].poll()
    assert (reading.present_value, reading.comp_h, reading.comp_pass, reading.comp_l) == (220, 1, 0, 0)


@pytest.mark.parametrize(
    ("protocol", "fault", "status", "counter"),
    [
        ("compoway", "drop", CommsStatus.TIMEOUT, "timeouts"),
        ("compoway", "stall", CommsStatus.TIMEOUT, "timeouts"),
        ("compoway", "garbage", CommsStatus.GARBAGE, "protocol_errors"),
        ("compoway", "corrupt", CommsStatus.CHECKSUM_ERROR, "protocol_errors"),
        ("compoway", "line_error", CommsStatus.END_CODE_ERROR, "protocol_errors"),
        ("modbus", "drop", CommsStatus.TIMEOUT, "timeouts"),
        ("modbus", "stall", CommsStatus.TIMEOUT, "timeouts"),
        ("modbus", "garbage", CommsStatus.GARBAGE, "protocol_errors"),
        ("modbus", "corrupt", CommsStatus.CHECKSUM_ERROR, "protocol_errors"),
        ("modbus", "line_error", CommsStatus.TIMEOUT, "timeouts"),  # RTU discards, never answers
    ],
)
def test_faults_keep_the_last_good_value_and_are_counted(meter, h, config, protocol, fault, status, counter):
    gateway, port, _ = rig(meter, protocol)
    good = gateway.poll()
    h.drive(meter, h.input_for(config, 20.0), start_ns=300_000_000)
    port.inject(fault, True)
    failed = gateway.poll()
    assert failed.comms_status == status
    assert failed.present_value == good.present_value == 123
    assert getattr(gateway.stats, counter) == 1
    port.inject(fault, False)
    assert gateway.poll().present_value == 200


@pytest.mark.parametrize("protocol", PROTOCOLS)
def test_response_code_error(meter, h, protocol):
    cfg = h.custom_config(comms={"max_read_elements": 1})  # the status + PV read needs 2
    gateway, _, _ = rig(K3GNMeter(cfg), protocol)
    assert gateway.poll().comms_status == CommsStatus.RESPONSE_CODE_ERROR


@pytest.mark.parametrize("protocol", PROTOCOLS)
def test_offline_meter_times_out_and_goes_stale(meter, protocol):
    gateway, _, _ = rig(meter, protocol, stale_after_polls=3)
    gateway.poll()
    meter.inject("offline", True)
    assert [gateway.poll().comms_status for _ in range(4)] == [1, 1, 7, 7]
    meter.inject("offline", False)
    assert gateway.poll().comms_status == CommsStatus.OK
    assert gateway.stats.timeouts == 4


@pytest.mark.parametrize("protocol", PROTOCOLS)
def test_vanished_port_is_reopened_through_the_factory(meter, protocol):
    server = make_server(K3GNServices(meter), protocol, 1)
    plugged = {"in": False}

    def factory() -> LoopbackPort:
        if not plugged["in"]:
            raise serial.SerialException("no such device")
        return LoopbackPort(server)

    first = LoopbackPort(server)
    gateway = K3GNGateway(first, protocol, 1, port_factory=factory, config=meter.config)
    gateway.poll()
    first.inject("vanish", True)
    assert gateway.poll().comms_status == CommsStatus.PORT_LOST
    assert gateway.poll().comms_status == CommsStatus.PORT_LOST  # factory fails: still unplugged
    plugged["in"] = True
    reading = gateway.poll()
    assert (reading.comms_status, reading.present_value) == (CommsStatus.OK, 123)
    assert gateway.stats.reconnects == 1


def test_reply_whose_bcc_is_02h_or_03h_is_read_whole(h, config):
    def reply_bcc(pv: int) -> int:
        return bcc(f"01000001010000{1 << 9:08X}{pv:08X}".encode() + b"\x03")

    pv = next(p for p in range(100, 150) if reply_bcc(p) in (0x02, 0x03))
    meter = K3GNMeter(config)
    h.drive(meter, h.input_for(config, pv / 10))
    gateway, _, _ = rig(meter, "compoway")
    assert (gateway.poll().comms_status, gateway.poll().present_value) == (0, pv)


def test_unreachable_port_without_factory_stays_lost(meter):
    gateway, port, _ = rig(meter, "compoway")
    port.inject("vanish", True)
    assert [gateway.poll().comms_status for _ in range(2)] == [6, 6]


@pytest.mark.parametrize(
    ("kwargs", "named"),
    [
        ({"protocol": "can"}, "protocol = 'can'"),
        ({"unit": 100}, "unit = 100"),
        ({"timeout_s": 0}, "timeout_s = 0"),
    ],
)
def test_bad_gateway_arguments(meter, kwargs, named):
    port = LoopbackPort(make_server(K3GNServices(meter), "compoway", 1))
    with pytest.raises(ParameterError, match=re.escape(named)):
        K3GNGateway(port, **kwargs)


def snake(name: str) -> str:
    return re.sub(r"(?<!^)(?=[A-Z])", "_", name).lower()


def test_fields_are_the_dbc_signals_and_readings_encode():
    db = cantools.database.load_file(str(DBC))
    for message, cls in (("K3GNDisplay", K3GNReading), ("K3GNGatewayStats", K3GNGatewayStats)):
        signals = [s.name for s in db.get_message_by_name(message).signals if s.name != "Counter"]
        assert sorted(snake(s) for s in signals) == sorted(cls.__dataclass_fields__)
    display = db.get_message_by_name("K3GNDisplay")
    names = {snake(s.name): s.name for s in display.signals}
    reading = K3GNReading(-19999, 4, 1, 0, 0, int(CommsStatus.STALE), 7)
    frame = display.encode({names[k]: v for k, v in vars(reading).items()} | {"Counter": 0})
    assert display.decode(frame)["PresentValue"] == -19999
    assert display.decode(frame, decode_choices=True)["CommsStatus"] == "Stale"
