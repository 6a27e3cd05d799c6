"""CompoWay/F server against frames written by hand from instruments.md 1.5-1.9."""

from __future__ import annotations

import pytest

from sensors.k3gn import CompowayFServer, K3GNMeter, K3GNServices
from sensors.k3gn.codes import EndCode
from sensors.k3gn.compowayf import bcc, decode_response

# the worked frames of instruments.md 1.5, literally
READ_PV = b"\x02010000101C00002000001\x03\x42"
READ_PV_MAX_MIN = b"\x02010000101C00002000003\x03\x40"
REPLY_PV_1234 = b"\x0201000001010000000004D2\x03\x70"
REPLY_PV_MINUS_50 = b"\x0201000001010000FFFFFFCE\x03\x04"
READ_ATTRIBUTES = b"\x02010000503\x03\x34"
READ_STATUS = b"\x02010000601\x03\x35"
ECHO_ABC = b"\x02010000801ABC\x03\x7b"
REPLY_BCC_ERROR = b"\x02010013\x03\x00"


def server_for(meter: K3GNMeter, unit: int = 1) -> CompowayFServer:
    return CompowayFServer(K3GNServices(meter), unit)


@pytest.fixture
def server(meter) -> CompowayFServer:
    return server_for(meter)


def test_bcc_of_the_worked_examples():
    assert bcc(b"000000503\x03") == 0x35  # KM-N3 example
    assert bcc(b"010001011101\x03") == 0x03  # a BCC that is itself ETX
    assert bcc(b"010013\x03") == 0x00


def test_read_pv_worked_frame_answers_1234(h):
    cfg = h.custom_config(scaling={"decimal_point": 2})
    meter = K3GNMeter(cfg)
    h.drive(meter, h.input_for(cfg, 12.34))
    assert server_for(meter).feed(READ_PV) == REPLY_PV_1234


def test_read_pv_worked_frame_answers_minus_50_in_twos_complement(h):
    cfg = h.custom_config(scaling={"display_1": -1.0, "display_2": 29.0, "decimal_point": 2})
    meter = K3GNMeter(cfg)
    h.drive(meter, h.input_for(cfg, -0.5))
    assert server_for(meter).feed(READ_PV) == REPLY_PV_MINUS_50


def test_read_pv_max_min_in_one_go(meter, h, config):
    t = h.drive(meter, h.input_for(config, 18.0), start_ns=300_000_000)
    h.drive(meter, h.input_for(config, 12.0), start_ns=t)
    # PV 120 = 78h, max 180 = B4h, min 120 (the fixture started at 12.3 -> 123, so min is 120)
    assert server_for(meter).feed(READ_PV_MAX_MIN) == h.spec_frame(
        "01000001010000" + "00000078" + "000000B4" + "00000078"
    )


def test_machine_attributes_status_and_echoback(server, h):
    assert server.feed(READ_ATTRIBUTES) == h.spec_frame("0100000503" + "0000" + "K3GN-NDC  " + "00D9")
    assert server.feed(READ_STATUS) == h.spec_frame("0100000601" + "0000" + "00" + "00")
    assert server.feed(ECHO_ABC) == h.spec_frame("0100000801" + "0000" + "ABC")
    assert server.served == 3


def test_status_word_reads_outputs_and_related_info_reads_errors(h, config):
    meter = K3GNMeter(config)
    h.drive(meter, 2.0e-3)  # input error, never measured
    server = server_for(meter)
    assert server.feed(h.spec_frame("010000101C00001000001")) == h.spec_frame("01000001010000" + "00000005")
    assert server.feed(READ_STATUS) == h.spec_frame("0100000601" + "0000" + "00" + "05")


# --- no reply ------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "frame",
    [
        b"\x02020000101C00002000001\x03\x41",  # another node (valid BCC)
        b"\x021A0000101C00002000001\x03\x12",  # node not BCD
        b"\x02010000101C00002000001",  # no ETX
        b"\x02010000101C00002000001\x03",  # no BCC
        b"010000101C00002000001\x03\x42",  # no STX
        b"\x02\x03\x03",  # nothing inside
    ],
)
def test_frames_that_get_no_reply(server, frame):
    assert server.feed(frame) == b""
    assert server.served == 0


def test_broadcast_is_processed_but_not_answered(server, meter, h):
    assert server.feed(h.spec_frame("XX00" + "0" + "30050001")) == b""  # comms writing on
    assert server.feed(h.spec_frame("XX00" + "0" + "0102C10000000001" + "00000064")) == b""  # high 10.0
    assert meter.read_variable("comparator_high") == 100
    assert server.served == 2


def test_new_stx_mid_frame_restarts_reception(server):
    assert server.feed(b"\x0201000" + READ_PV[:-5] + READ_ATTRIBUTES) == server.feed(READ_ATTRIBUTES)
    assert server.rejected["restarted"] == 2


def test_bcc_of_02h_and_03h_is_read_as_bcc(server, h):
    for target in (0x02, 0x03):
        text = next(
            f"010000801{a}{b}"
            for a in map(chr, range(0x20, 0x7F))
            for b in map(chr, range(0x20, 0x7F))
            if bcc(f"010000801{a}{b}".encode() + b"\x03") == target
        )
        frame = h.spec_frame(text)
        assert frame[-1] == target
        assert server.feed(frame) == h.spec_frame("0100000801" + "0000" + text[-2:])


def test_split_feeding_gives_the_same_answer(server):
    whole = server.feed(READ_PV)
    parts = b"".join(server.feed(bytes([b])) for b in READ_PV)
    assert parts == whole != b""


# --- end codes and their priority ----------------------------------------------------------------
def with_bad_bcc(frame: bytes) -> bytes:
    return frame[:-1] + bytes([frame[-1] ^ 0xFF])


@pytest.mark.parametrize(
    ("text", "end_code"),
    [
        ("01010101C00002000001", "16"),  # sub-address 01
        ("010010101C00002000001", "14"),  # SID 1
        ("01000010", "14"),  # incomplete MRC/SRC
        ("010000101C0000Z000001", "14"),  # non-hex data
        ("010000101c00002000001", "14"),  # lower-case hex
        ("0100", "14"),  # no SID
        ("01", "16"),  # no sub-address
    ],
)
def test_end_codes(server, h, text, end_code):
    assert server.feed(h.spec_frame(text)) == h.spec_frame(f"0100{end_code}")


def test_bcc_error_reply_is_the_worked_frame(server):
    assert server.feed(with_bad_bcc(READ_PV)) == REPLY_BCC_ERROR
    assert server.rejected == {"bcc": 1}


def test_frame_with_no_sub_address_and_bad_bcc_answers_sub_address_00_end_code_13(server):
    # Omron ZEN / Rockwell 900-TC worked example
    assert server.feed(b"\x0201\x03\x00") == REPLY_BCC_ERROR


def test_frame_too_long_beats_bcc(server, h):
    long_frame = h.spec_frame("010000801" + "A" * 220)
    assert server.feed(long_frame) == h.spec_frame("010018")
    assert server.feed(with_bad_bcc(long_frame)) == h.spec_frame("010018")


@pytest.mark.parametrize(
    ("errors", "end_code"),
    [
        ({EndCode.PARITY}, "10"),
        ({EndCode.OVERRUN}, "12"),
        ({EndCode.PARITY, EndCode.FRAMING}, "11"),
        ({EndCode.OVERRUN, EndCode.PARITY}, "10"),
    ],
)
def test_line_errors_beat_frame_too_long_and_bcc(server, h, errors, end_code):
    frame = with_bad_bcc(h.spec_frame("010000801" + "A" * 220))
    server.feed(frame[:5])
    for code in errors:
        server.line_error(code)
    assert server.feed(frame[5:]) == h.spec_frame(f"0100{end_code}")


def test_bcc_beats_sub_address_and_sub_address_beats_format(server, h):
    assert server.feed(with_bad_bcc(h.spec_frame("0101101"))) == REPLY_BCC_ERROR
    assert server.feed(h.spec_frame("0101Z")) == h.spec_frame("010016")


def test_format_beats_command_error(server, h):
    assert server.feed(h.spec_frame("0100099990Z")) == h.spec_frame("010014")
    assert server.feed(h.spec_frame("0100099990")) == h.spec_frame("01000F99990401")


# --- response codes and their priority -----------------------------------------------------------
COMMS_ON = "30050001"


def rd(var_type: str, address: str, count: str, bit: str = "00", extra: str = "") -> str:
    """01 01 command text: type(2) address(4) bit position(2) count(4)."""
    return f"0101{var_type}{address}{bit}{count}{extra}"


def wr(var_type: str, address: str, count: str, data: str, bit: str = "00") -> str:
    """01 02 command text."""
    return f"0102{var_type}{address}{bit}{count}{data}"


@pytest.mark.parametrize(
    ("setup", "command", "response"),
    [
        ([], "9999", "0401"),  # unsupported service
        ([], "0104C00002", "0401"),  # compound read is not emulated
        ([], rd("C0", "0002", "0001", extra="0"), "1001"),  # 13 characters
        ([], "050300", "1001"),
        ([], "0801" + "A" * 201, "1001"),
        ([], "3005000100", "1001"),
        ([], rd("C0", "0002", "001"), "1002"),  # 11 characters
        ([], "3005000", "1002"),
        ([], "0102C0000200", "1002"),
        ([], rd("C9", "0000", "0001"), "1101"),  # type C9 is not in the map
        ([], rd("C0", "0005", "0001"), "1103"),  # start address 0005
        ([], rd("C0", "0004", "0002"), "1104"),  # end address 0005
        ([], rd("C0", "0002", "0000"), "1104"),  # zero elements: end before start
        ([COMMS_ON], wr("C1", "0000", "0002", "00000064"), "1003"),  # 2 elements, 1 given
        ([COMMS_ON], wr("C1", "0000", "0001", "0064"), "1003"),  # half an element
        ([], rd("C0", "0002", "0001", bit="01"), "1100"),  # bit position 01
        ([], "30050A00", "1100"),  # unknown operation command
        ([], "30050002", "1100"),  # comms writing with related info 02
        ([COMMS_ON], wr("C1", "0000", "0001", "000186A0"), "1100"),  # 100000 > 99999
        ([COMMS_ON], wr("C0", "0002", "0001", "00000001"), "3003"),  # C0 is read-only
        ([], wr("C1", "0000", "0001", "00000064"), "2203"),  # comms writing off
        ([COMMS_ON], wr("C4", "000D", "0001", "00000002"), "2203"),  # needs setting area 1
        ([COMMS_ON], "30050B00", "2203"),  # initialise settings needs setting area 1
        ([], "30050100", "2203"),  # reset needs comms writing on
        # priorities: the first detected wins
        ([], rd("C9", "0000", "0001", extra="00"), "1001"),  # too long before area type
        ([], rd("C9", "0005", "0001"), "1101"),  # area type before start address
        ([], rd("C0", "0005", "0009"), "1103"),  # start before end address
        ([COMMS_ON], wr("C1", "0000", "0009", "00000064"), "1104"),  # end address before count
        ([COMMS_ON], wr("C1", "0000", "0002", "00000064", bit="01"), "1003"),  # count before parameter
        ([], wr("C0", "0002", "0001", "00000001", bit="01"), "1100"),  # parameter before read-only
        ([], wr("C0", "0002", "0001", "00000001"), "3003"),  # read-only before operation
        ([], wr("C1", "0000", "0001", "000186A0"), "1100"),  # parameter before operation
    ],
)
def test_response_codes(server, h, setup, command, response):
    for step in setup:
        assert decode_response(server.feed(h.spec_frame("01000" + step))).response_code == "0000"
    assert server.feed(h.spec_frame("01000" + command)) == h.spec_frame(f"01000F{command[:4]}{response}")
    assert server.rejected == {"command": 1}


def test_response_too_long_above_max_read_elements(h):
    cfg = h.custom_config(comms={"max_read_elements": 2})
    server = server_for(K3GNMeter(cfg))
    assert server.feed(h.spec_frame("01000" + rd("C0", "0000", "0003"))) == h.spec_frame("01000F0101110B")


# --- writes and operation commands ---------------------------------------------------------------
def ok(server: CompowayFServer, h, command: str) -> str:
    response = decode_response(server.feed(h.spec_frame("01000" + command)))
    assert (response.end_code, response.response_code) == ("00", "0000")
    return response.data


def test_write_band_then_read_back(server, meter, h):
    ok(server, h, COMMS_ON)
    ok(server, h, wr("C1", "0000", "0002", "00000078" + "FFFFFFF6"))  # high 12.0, low -1.0
    assert ok(server, h, rd("C1", "0000", "0002")) == "00000078FFFFFFF6"
    assert (meter.read_variable("comparator_high"), meter.read_variable("comparator_low")) == (120, -10)


def test_setting_area_1_allows_the_decimal_point_and_holds_measurement(server, meter, h, config):
    ok(server, h, COMMS_ON)
    ok(server, h, "30050700")  # move to setting area 1
    ok(server, h, wr("C4", "000D", "0001", "00000002"))
    assert ok(server, h, "0601") == "0100"  # stopped
    h.drive(meter, h.input_for(config, 20.0), start_ns=300_000_000)
    assert meter.present_value == 1230  # held at 12.3 with two decimals
    ok(server, h, "30050B00")  # initialise settings
    assert meter.decimal_point == 1
    assert server.feed(h.spec_frame("01000" + "30050600")) == b""  # software reset: no reply
    assert ok(server, h, "0601") == "0001"  # running, no measurement yet
    assert decode_response(server.feed(h.spec_frame("01000" + "30050100"))).response_code == "2203"


def test_reset_command_resets_max_min_hold(server, meter, h, config):
    t = h.drive(meter, h.input_for(config, 25.0), start_ns=300_000_000)
    h.drive(meter, h.input_for(config, 12.3), start_ns=t)
    ok(server, h, COMMS_ON)
    ok(server, h, "30050100")
    assert ok(server, h, rd("C0", "0003", "0002")) == "0000007B0000007B"


def test_bank_select_accepts_0_to_7(server, h):
    ok(server, h, COMMS_ON)
    ok(server, h, "30050207")
    assert server.services.bank == 7
    assert decode_response(server.feed(h.spec_frame("01000" + "30050208"))).response_code == "1100"


def test_offline_meter_answers_nothing(server, meter):
    meter.inject("offline", True)
    assert server.feed(READ_PV) == b""
    meter.inject("offline", False)
    assert server.feed(READ_PV) != b""
