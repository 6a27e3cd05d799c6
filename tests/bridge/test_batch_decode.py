"""The vectorised decoder against a per-frame cantools reference, and its bookkeeping."""

from __future__ import annotations

import can
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from reliability_harness import reference_decode

from bridge.batch_decode import REJECT_REASONS, STATUS, BatchDecoder
from bridge.frames import frames_from_messages
from daq.records import BusStatistics, FrameBatch

KNOWN_IDS = (0x100, 0x101, 0x110, 0x120, 0x130, 0x131)


def _batch(rows: list[tuple[int, bool, bool, bool, int, bytes]]) -> FrameBatch:
    """FrameBatch of ``(id, extended, remote, error, dlc, data)`` rows, t_ns = 1 ms * row."""
    data = np.zeros((len(rows), 8), np.uint8)
    for i, row in enumerate(rows):
        data[i, : len(row[5])] = np.frombuffer(row[5], np.uint8)
    return FrameBatch(
        t_ns=np.arange(len(rows), dtype=np.int64) * 1_000_000,
        arbitration_id=np.array([r[0] for r in rows], np.uint32),
        is_extended=np.array([r[1] for r in rows], bool),
        is_remote=np.array([r[2] for r in rows], bool),
        is_error=np.array([r[3] for r in rows], bool),
        dlc=np.array([r[4] for r in rows], np.uint8),
        data=data,
    )


def _reference(db, row) -> tuple[str, dict[str, float] | None]:
    """Per-frame classification and values with cantools, written independently of the decoder."""
    frame_id, extended, remote, error, dlc, data = row
    kind, _, values = reference_decode(db, frame_id, extended, remote, error, dlc, data)
    return kind, values


def _valid_frame(codec, message_values):
    """Rows of in-range frames encoded from random physical values."""

    @st.composite
    def frame(draw):
        message = codec.by_id[draw(st.sampled_from(KNOWN_IDS))]
        data = message.encode(draw(message_values(message)))
        return (message.frame_id, False, False, False, message.length, data)

    return frame()


_random_frame = st.tuples(
    st.one_of(st.sampled_from(KNOWN_IDS), st.integers(0, 0x7FF)),
    st.booleans() | st.just(False),
    st.sampled_from([False] * 9 + [True]),
    st.sampled_from([False] * 9 + [True]),
    st.one_of(st.just(8), st.integers(0, 15)),
    st.binary(min_size=8, max_size=8),
).map(lambda r: (*r[:5], r[5][: min(r[4], 8)] + bytes(8 - min(r[4], 8))))


@settings(max_examples=200, deadline=None)
@given(data=st.data())
def test_batch_equals_per_frame_cantools(db, codec, message_values, data):
    rows = data.draw(st.lists(st.one_of(_random_frame, _valid_frame(codec, message_values)), max_size=60))
    decoded = BatchDecoder(db).decode(_batch(rows))

    expected_counts = dict.fromkeys(REJECT_REASONS, 0)
    got = {int(r): (name, i) for name, m in decoded.messages.items() for i, r in enumerate(m.rows)}
    for index, row in enumerate(rows):
        verdict, values = _reference(db, row)
        if verdict != "decoded":
            expected_counts[verdict] += 1
            assert index not in got
            continue
        name, position = got[index]
        assert name == db.get_message_by_frame_id(row[0]).name
        assert {s: m[position] for s, m in decoded.messages[name].signals.items()} == values
        assert decoded.messages[name].t_ns[position] == index * 1_000_000
    assert decoded.rejected == expected_counts
    assert decoded.received == len(rows) == decoded.decoded + sum(decoded.rejected.values())


def test_every_message_present_even_when_empty(db):
    decoded = BatchDecoder(db).decode(FrameBatch.empty())
    assert sorted(decoded.messages) == sorted(m.name for m in db.messages)
    assert all(len(m) == 0 for m in decoded.messages.values())
    assert decoded.received == decoded.decoded == 0


def test_hand_built_frames_are_classified(db, codec):
    radar = dict(PulseCount=7, PulseRate=12.5, LastEdgeAge=0.00321, Quality=80, SignalValid=1, Counter=3)
    good = codec["RadarSpeed"].encode(radar)
    bad_quality = codec["RadarSpeed"].encode(radar | {"Quality": 100})[:6] + bytes([101]) + good[7:]
    rows = [
        (0x110, False, False, False, 8, good),
        (0x110, True, False, False, 8, good),  # extended ID 0x110: malformed
        (0x110, False, True, False, 8, bytes(8)),  # remote frame
        (0x000, False, False, True, 8, bytes(8)),  # error frame
        (0x7FF, False, False, False, 8, good),  # unknown
        (0x110, False, False, False, 6, good[:6]),  # short
        (0x110, False, False, False, 8, bad_quality),  # Quality 101 > 100
    ]
    decoded = BatchDecoder(db).decode(_batch(rows))
    assert decoded.rejected == {
        "malformed": 3,
        "unknown_id": 1,
        "wrong_dlc": 1,
        "out_of_range": 1,
        "implausible_jump": 0,  # needs the frames before: bridge.counters.JumpFilter
    }
    assert decoded.error_frames == 1
    radar_out = decoded.messages["RadarSpeed"]
    assert radar_out.rows.tolist() == [0]
    assert radar_out.signals["PulseRate"][0] == pytest.approx(12.5, abs=1e-12)
    assert radar_out.signals["LastEdgeAge"][0] == pytest.approx(0.00321, abs=1e-12)

    stats = BusStatistics()
    decoded.add_to(stats)
    decoded.add_to(stats)
    assert (stats.received, stats.decoded, stats.error_frames) == (14, 2, 2)
    assert stats.received == stats.decoded + stats.rejected_total


def test_frames_from_messages_round_trip(db, codec):
    values = dict(Polls=5, Timeouts=1, ProtocolErrors=0, Reconnects=2, Counter=9)
    messages = [
        can.Message(
            timestamp=1.5,
            arbitration_id=0x131,
            is_extended_id=False,
            data=codec.encode("K3GNGatewayStats", values),
        ),
        can.Message(timestamp=1.25, arbitration_id=0x1ABCDE, is_extended_id=True, data=b"\x01\x02"),
        can.Message(timestamp=2.0, is_error_frame=True),
    ]
    frames = frames_from_messages(messages)
    assert frames.t_ns.tolist() == [1_500_000_000, 1_250_000_000, 2_000_000_000]
    assert frames.dlc.tolist() == [8, 2, 0]
    assert frames.data[1].tolist() == [1, 2, 0, 0, 0, 0, 0, 0]
    decoded = BatchDecoder(db).decode(frames)
    assert {s: v[0] for s, v in decoded.messages["K3GNGatewayStats"].signals.items()} == values
    assert decoded.rejected["malformed"] == 2


def test_per_frame_status_matches_the_counts(db, codec):
    """Each frame's status code (0 decoded, else 1 + its reason) agrees with the batch's counts."""
    good = codec.encode("RadarSpeed", {s.name: 0 for s in db.get_message_by_name("RadarSpeed").signals})
    rows = [
        (0x110, False, False, False, 8, good),  # decoded
        (0x110, False, True, False, 8, good),  # remote: malformed
        (0x7FF, False, False, False, 8, good),  # unknown id
        (0x110, False, False, False, 6, good[:6]),  # wrong dlc
    ]
    data = np.zeros((len(rows), 8), np.uint8)
    for i, row in enumerate(rows):
        data[i, : len(row[5])] = np.frombuffer(row[5], np.uint8)
    frames = FrameBatch(
        t_ns=np.arange(len(rows), dtype=np.int64),
        arbitration_id=np.array([r[0] for r in rows], np.uint32),
        is_extended=np.array([r[1] for r in rows]),
        is_remote=np.array([r[2] for r in rows]),
        is_error=np.array([r[3] for r in rows]),
        dlc=np.array([r[4] for r in rows], np.uint8),
        data=data,
    )
    decoded = BatchDecoder(db).decode(frames)
    assert decoded.status.tolist() == [0, STATUS["malformed"], STATUS["unknown_id"], STATUS["wrong_dlc"]]
    assert np.bincount(decoded.status, minlength=len(REJECT_REASONS) + 1)[1:].tolist() == [
        decoded.rejected[r] for r in REJECT_REASONS
    ]
