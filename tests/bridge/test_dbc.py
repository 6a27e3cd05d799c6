"""The DBC contract as loaded: IDs, cycle times, ranges, and the look-ups' errors."""

from __future__ import annotations

import pytest

from bridge.dbc import bitrate, cycle_time_ns, load_database, message_by_id, message_by_name, signal_range
from model.errors import ParameterError

CONTRACT = {  # docs/architecture.md: ID -> (name, cycle ms, sender)
    0x100: ("TorqueBridge", 1, "TorqueAmp"),
    0x101: ("TorqueAmpConfig", 100, "TorqueAmp"),
    0x110: ("RadarSpeed", 10, "Radar"),
    0x120: ("WheelPickup", 10, "Pickup"),
    0x130: ("K3GNDisplay", 100, "K3GNGateway"),
    0x131: ("K3GNGatewayStats", 1000, "K3GNGateway"),
}


def test_database_matches_the_architecture_contract():
    db = load_database()
    assert db is load_database()  # cached
    assert {
        m.frame_id: (m.name, cycle_time_ns(m) // 1_000_000, m.senders[0]) for m in db.messages
    } == CONTRACT
    assert bitrate() == 500_000
    for message in db.messages:
        assert not message.is_extended_frame and message.length == 8
        assert message.comment
        counter = message.get_signal_by_name("Counter")
        assert (counter.length, counter.is_signed, signal_range(counter)) == (4, False, (0.0, 15.0))
        assert all(s.comment for s in message.signals)


def test_lookups():
    assert message_by_id(0x110).name == "RadarSpeed"
    assert message_by_name("K3GNDisplay").frame_id == 0x130
    assert signal_range(message_by_name("TorqueAmpConfig").get_signal_by_name("AmplifierTemp")) == (
        -327.68,
        327.67,
    )
    with pytest.raises(ParameterError, match="frame_id=0x7FF is not in the DBC"):
        message_by_id(0x7FF)
    with pytest.raises(ParameterError, match="message='Radar' is not in the DBC"):
        message_by_name("Radar")
