"""The bus factory: no hidden configuration, and one clear line for each failure."""

from __future__ import annotations

import errno
import socket

import can
import pytest

from bridge import bus as bus_module
from bridge.bus import DEFAULT_VIRTUAL_CHANNEL, load_bus_config, open_bus
from bridge.errors import BusError


def _socketcan_available() -> bool:
    try:
        socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW).close()
    except (AttributeError, OSError):
        return False
    return True


def test_virtual_is_the_default_and_preserves_timestamps():
    sender, receiver = open_bus(), open_bus()
    try:
        assert (
            sender.channel_info == receiver.channel_info == f"Virtual bus channel {DEFAULT_VIRTUAL_CHANNEL}"
        )
        sender.send(can.Message(arbitration_id=0x110, data=bytes(8), is_extended_id=False, timestamp=12.5))
        received = receiver.recv(1.0)
        assert received is not None and received.timestamp == 12.5
    finally:
        sender.shutdown()
        receiver.shutdown()


def test_config_files_and_environment_are_ignored(tmp_path, monkeypatch):
    (tmp_path / ".canrc").write_text("[default]\ninterface = socketcan\nchannel = can9\n")
    monkeypatch.setenv("HOME", str(tmp_path))
    monkeypatch.setenv("CAN_INTERFACE", "socketcan")
    monkeypatch.setenv("CAN_CHANNEL", "can7")
    monkeypatch.setenv("CAN_CONFIG", '{"receive_own_messages": true}')
    with open_bus(channel="iso") as bus:
        assert bus.channel_info == "Virtual bus channel iso"
        assert bus.receive_own_messages is False


def test_bus_config_file_is_read_only_on_request(tmp_path):
    path = tmp_path / "bus.ini"
    path.write_text("[default]\ninterface = virtual\nchannel = rig\nreceive_own_messages = True\n")
    assert load_bus_config(path) == {"interface": "virtual", "channel": "rig", "receive_own_messages": True}
    with pytest.raises(BusError, match="does not exist"):
        load_bus_config(tmp_path / "missing.ini")
    with pytest.raises(BusError, match=r"no \[other\] section"):
        load_bus_config(path, "other")


def test_unknown_interface_lists_the_known_ones():
    with pytest.raises(BusError) as info:
        open_bus("nosuchbus", "x")
    assert "unknown interface 'nosuchbus'" in str(info.value)
    assert "socketcan" in str(info.value) and "virtual" in str(info.value)


def test_socketcan_needs_a_channel():
    with pytest.raises(BusError, match="needs a channel"):
        open_bus("socketcan")


@pytest.mark.skipif(
    _socketcan_available(), reason="this host has SocketCAN; the no-AF_CAN message is untestable"
)
def test_socketcan_without_kernel_support_says_so():
    with pytest.raises(BusError) as info:
        open_bus("socketcan", "vcan0")
    text = str(info.value)
    assert text.startswith("cannot open socketcan channel 'vcan0': SocketCAN is not available")
    assert "\n" not in text


def _failing_bus(exc: BaseException):
    def bus(**_kwargs):
        raise exc

    return bus


@pytest.mark.parametrize(
    ("raised", "expected"),
    [
        (OSError(errno.ENODEV, "No such device"), "no such device"),
        (OSError(errno.ENETDOWN, "Network is down"), "interface is down"),
        (PermissionError(errno.EACCES, "Permission denied"), "permission denied"),
        (OSError(errno.EPERM, "Operation not permitted"), "permission denied"),
        (can.CanInitializationError("failed to open", error_code=errno.ENODEV), "no such device"),
        (RuntimeError("driver exploded"), "driver exploded"),
    ],
)
def test_open_failures_map_to_one_line(monkeypatch, raised, expected):
    monkeypatch.setattr(bus_module.can, "Bus", _failing_bus(raised))
    with pytest.raises(BusError) as info:
        open_bus("socketcan", "can0")
    text = str(info.value)
    assert text.startswith("cannot open socketcan channel 'can0': ")
    assert expected in text
    assert "\n" not in text


def test_errno_found_through_the_cause_chain(monkeypatch):
    try:
        try:
            raise OSError(errno.ENETDOWN, "Network is down")
        except OSError as inner:
            raise can.CanInitializationError("bind failed") from inner
    except can.CanInitializationError as wrapped:
        outer = wrapped
    monkeypatch.setattr(bus_module.can, "Bus", _failing_bus(outer))
    with pytest.raises(BusError, match="interface is down"):
        open_bus("socketcan", "can0")
