"""Value tables and counter widths come from the DBC, so code and bus contract cannot drift apart."""

from __future__ import annotations

import cantools

from bridge.dbc import load_database, signal_modulus, value_table
from bridge.k3gn_gateway import DBC_POLLS_MODULO, DBC_RECONNECTS_MODULO, CommsStatus

_DBC = """VERSION ""
BO_ 16 Probe: 2 Vector__XXX
 SG_ State : 0|3@1+ (1,0) [0|7] "" Vector__XXX
 SG_ Count : 8|8@1+ (1,0) [0|255] "" Vector__XXX
VAL_ 16 State 0 "OK" 1 "PortLost" 2 "CRC16Error" ;
"""


def test_a_value_table_is_read_as_upper_snake_names():
    db = cantools.database.load_string(_DBC, database_format="dbc")
    assert value_table("Probe", "State", db) == {"OK": 0, "PORT_LOST": 1, "CRC16_ERROR": 2}
    assert signal_modulus("Probe", "Count", db) == 256


def test_comms_status_is_the_dbcs_value_table():
    signal = load_database().get_message_by_name("K3GNDisplay").get_signal_by_name("CommsStatus")
    assert {status.value for status in CommsStatus} == set(signal.choices)
    assert next(v for v, text in signal.choices.items() if str(text) == "PortLost") == CommsStatus.PORT_LOST


def test_the_gateway_counters_wrap_at_their_dbc_widths():
    stats = load_database().get_message_by_name("K3GNGatewayStats")
    assert 1 << stats.get_signal_by_name("Polls").length == DBC_POLLS_MODULO
    assert 1 << stats.get_signal_by_name("Reconnects").length == DBC_RECONNECTS_MODULO


def test_every_rolling_counter_wraps_at_the_modulus_the_code_uses():
    from bridge.counters import COUNTER_MODULUS, COUNTER_SIGNAL

    widths = {m.name: m.get_signal_by_name(COUNTER_SIGNAL).length for m in load_database().messages}
    assert {1 << width for width in widths.values()} == {COUNTER_MODULUS}, widths
