"""The fast codec against cantools, bit for bit, and its refusals."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from bridge.codec import Codec, encode
from bridge.errors import DbcError, EncodeError

MESSAGES = ("TorqueBridge", "TorqueAmpConfig", "RadarSpeed", "WheelPickup", "K3GNDisplay", "K3GNGatewayStats")


def test_codec_covers_every_dbc_message(db, codec):
    assert sorted(codec.messages) == sorted(m.name for m in db.messages) == sorted(MESSAGES)
    assert {c.frame_id for c in codec.by_id.values()} == {m.frame_id for m in db.messages}


@pytest.mark.parametrize("name", MESSAGES)
@settings(max_examples=300, deadline=None)
@given(data=st.data())
def test_encode_equals_cantools_bit_for_bit(db, codec, message_values, name, data):
    values = data.draw(message_values(codec[name]))
    assert codec.encode(name, values) == db.encode_message(name, values, strict=True)


def test_hand_built_torque_frame():
    # BridgeCounts = -2 -> 0xFFFFFE (24-bit two's complement), Overrange bit 24, Counter 0xA at bits 28..31,
    # ExcitationSense 10 V -> 50000 = 0xC350 at bits 32..47, ExcitationCurrent 28.5 mA -> 2850 = 0x0B22.
    values = dict(
        BridgeCounts=-2,
        Overrange=1,
        ShuntCalActive=0,
        ExcitationFault=0,
        Counter=10,
        ExcitationSense=10.0,
        ExcitationCurrent=28.5,
    )
    assert encode("TorqueBridge", values) == bytes([0xFE, 0xFF, 0xFF, 0xA1, 0x50, 0xC3, 0x22, 0x0B])


def _radar(**changes):
    values = dict(PulseCount=1, PulseRate=2.0, LastEdgeAge=0.001, Quality=90, SignalValid=1, Counter=0)
    return values | changes


def test_values_round_to_the_raw_grid(codec):
    # 0.00104 s / 1e-5 s = 104.0; 0.001044 -> 104.4 -> 104; 0.001046 -> 105
    frame = codec["RadarSpeed"].encode(_radar(LastEdgeAge=0.001044))
    assert int.from_bytes(frame[4:6], "little") == 104
    frame = codec["RadarSpeed"].encode(_radar(LastEdgeAge=0.001046))
    assert int.from_bytes(frame[4:6], "little") == 105


@pytest.mark.parametrize(
    ("signal", "value"),
    [("Quality", 101), ("Quality", -1), ("PulseRate", 6553.6), ("LastEdgeAge", 0.7), ("Counter", 16)],
)
def test_out_of_range_raises_naming_message_signal_value_and_range(codec, signal, value):
    with pytest.raises(EncodeError) as info:
        codec["RadarSpeed"].encode(_radar(**{signal: value}))
    text = str(info.value)
    assert f"RadarSpeed.{signal}" in text
    assert repr(value) in text
    assert "range [" in text


def test_missing_and_unknown_signals_raise(codec):
    values = _radar()
    del values["Quality"]
    with pytest.raises(EncodeError, match=r"Quality.*missing"):
        codec["RadarSpeed"].encode(values)
    with pytest.raises(EncodeError, match=r"unknown signal.*Speed"):
        codec["RadarSpeed"].encode(_radar(Speed=3.0))


def test_values_in_signal_order_pack_as_by_name(codec):
    values = _radar(Counter=5)
    radar = codec["RadarSpeed"]
    assert radar.pack_values([values[s.name] for s in radar.signals]) == radar.pack(values)
    with pytest.raises(EncodeError, match=r"RadarSpeed: 5 values for 6 signals"):
        radar.pack_values([1, 2.0, 0.001, 90, 1])


@pytest.mark.parametrize("value", [math.nan, math.inf, "7", None])
def test_non_numbers_raise(codec, value):
    with pytest.raises(EncodeError, match=r"PulseRate.*not a finite number"):
        codec["RadarSpeed"].encode(_radar(PulseRate=value))


def test_unknown_message_raises(codec):
    with pytest.raises(EncodeError, match=r"message='Nope'.*TorqueBridge"):
        codec.encode("Nope", {})


def test_booleans_encode_as_bits(codec):
    assert codec["RadarSpeed"].encode(_radar(SignalValid=True)) == codec["RadarSpeed"].encode(_radar())


def test_unsupported_dbc_features_are_refused():
    import cantools

    big_endian = cantools.database.load_string(
        'VERSION ""\nBU_: A\nBO_ 1 M: 8 A\n SG_ S : 7|8@0+ (1,0) [0|255] "" A\n', database_format="dbc"
    )
    with pytest.raises(DbcError, match=r"M\.S: only little-endian"):
        Codec(big_endian)
    too_wide = cantools.database.load_string(
        'VERSION ""\nBU_: A\nBO_ 1 M: 8 A\n SG_ S : 0|8@1+ (1,0) [0|300] "" A\n', database_format="dbc"
    )
    with pytest.raises(DbcError, match=r"M\.S: range \[0, 300\] does not fit 8 bits"):
        Codec(too_wide)
