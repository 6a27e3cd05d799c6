"""Hypothesis fuzzing of the servers' ``feed()`` and of the response decoder."""

from __future__ import annotations

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sensors.k3gn import CompowayFServer, K3GNMeter, K3GNServices, ModbusServer, load_config
from sensors.k3gn.compowayf import ETX, FrameError, decode_response, encode_command, encode_read
from sensors.k3gn.modbus import encode_read_holding, with_crc

CONFIG = load_config()
MAX_RESPONSE = 300  # longest possible reply: 25 x 8 hex characters + header, well under this
ECHO = encode_command(1, "0801", "ABC")
ECHO_REPLY = b"\x0201000008010000ABC\x03\x4b"
MODBUS_ECHO = with_crc(bytes.fromhex("01 08 00 00 12 34"))

VALID_COMPOWAY = [
    encode_read(1, 0xC0, 0x0001, 4),
    encode_command(1, "0503"),
    encode_command(1, "0601"),
    encode_command(1, "30050001"),
    encode_command(1, "0102", "C100000000010000007B"),
    encode_command("XX", "0801", "HELLO"),
    ECHO,
]
VALID_MODBUS = [
    encode_read_holding(1, 0x0002, 4),
    with_crc(bytes.fromhex("01 06 00 00 00 01")),
    with_crc(bytes.fromhex("01 10 01 00 00 02 04 00 00 00 7B")),
    with_crc(bytes.fromhex("00 06 00 00 01 00")),
    MODBUS_ECHO,
]


def mutated(frames: list[bytes]) -> st.SearchStrategy[bytes]:
    """A valid frame with bytes replaced, inserted or deleted."""

    @st.composite
    def build(draw: st.DrawFn) -> bytes:
        frame = bytearray(draw(st.sampled_from(frames)))
        for _ in range(draw(st.integers(1, 4))):
            op = draw(st.sampled_from(("replace", "insert", "delete")))
            i = draw(st.integers(0, max(len(frame) - 1, 0)))
            if op == "replace" and frame:
                frame[i] = draw(st.integers(0, 255))
            elif op == "insert":
                frame.insert(i, draw(st.integers(0, 255)))
            elif frame:
                del frame[i]
        return bytes(frame)

    return build()


def streams(frames: list[bytes]) -> st.SearchStrategy[list[bytes]]:
    return st.lists(st.one_of(st.binary(max_size=64), mutated(frames), st.sampled_from(frames)), max_size=8)


def fresh_services() -> K3GNServices:
    meter = K3GNMeter(CONFIG)
    for k in range(200):
        meter.update(k * 1_000_000, 12e-3)
    return K3GNServices(meter)


FUZZ = settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@FUZZ
@given(streams(VALID_COMPOWAY))
def test_compoway_feed_never_raises_is_bounded_and_recovers(chunks):
    server = CompowayFServer(fresh_services(), 1)
    for chunk in chunks:
        out = server.feed(chunk)
        assert len(out) <= chunk.count(bytes([ETX])) * MAX_RESPONSE + MAX_RESPONSE
    # a BCC-pending frame may swallow the next STX as its BCC: the second echo is always answered
    assert server.feed(ECHO + ECHO).endswith(ECHO_REPLY)


@FUZZ
@given(streams(VALID_MODBUS))
def test_modbus_feed_never_raises_is_bounded_and_recovers_after_the_gap(chunks):
    server = ModbusServer(fresh_services(), 1)
    for chunk in chunks:
        out = server.feed(chunk)
        assert len(out) <= (len(chunk) // 4 + 1) * MAX_RESPONSE
    server.silence()
    assert server.feed(MODBUS_ECHO) == MODBUS_ECHO


@FUZZ
@given(st.one_of(st.binary(max_size=80), mutated([ECHO_REPLY, b"\x02010013\x03\x00"])))
def test_decode_response_raises_only_frame_error(frame):
    try:
        decode_response(frame)
    except FrameError as exc:
        assert exc.kind in ("bcc", "garbage")
