"""Frames kept as values and packed a message at a time: the same words, order and refusals as one
frame at a time through ``pack_values``."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from bridge.codec import MessageCodec, SignalLayout
from bridge.errors import EncodeError
from bridge.frame_store import FrameStore
from bridge.frames import frames_from_rows, timestamps_ns

MESSAGES = ("TorqueBridge", "TorqueAmpConfig", "RadarSpeed", "WheelPickup", "K3GNDisplay", "K3GNGatewayStats")


def _value(layout: SignalLayout) -> st.SearchStrategy[float | int | bool]:
    """Inside the DBC range, just outside it, half-way between grid points, or not finite."""
    span = layout.maximum - layout.minimum
    return st.one_of(
        st.integers(layout.raw_min, layout.raw_max).map(lambda raw: raw * layout.scale + layout.offset),
        st.integers(layout.raw_min, layout.raw_max).map(
            lambda raw: (raw + 0.5) * layout.scale + layout.offset
        ),
        st.floats(layout.minimum - 0.01 * span, layout.maximum + 0.01 * span),
        st.integers(math.floor(layout.minimum) - 2, math.ceil(layout.maximum) + 2),
        st.booleans(),
        st.sampled_from([math.nan, math.inf, -math.inf]),
    )


def _rows(message: MessageCodec) -> st.SearchStrategy[list[list[float | int | bool]]]:
    return st.lists(st.tuples(*(_value(s) for s in message.signals)).map(list), min_size=1, max_size=40)


def _pack_one_by_one(message: MessageCodec, rows: list[list]) -> tuple[list[int], int]:
    words = []
    for i, row in enumerate(rows):
        try:
            words.append(message.pack_values(row))
        except EncodeError:
            return words, i
    return words, -1


@pytest.mark.parametrize("name", MESSAGES)
@settings(max_examples=200, deadline=None)
@given(data=st.data())
def test_pack_columns_gives_the_words_and_the_first_refusal_of_pack_values(codec, name, data):
    message = codec[name]
    assert message.packs_columns
    rows = data.draw(_rows(message))
    words, refused = message.pack_columns(np.array(rows, dtype=np.float64))
    expected, expected_refused = _pack_one_by_one(message, rows)
    assert refused == expected_refused
    assert words.dtype == np.uint64
    assert words[: len(expected)].tolist() == expected


def _counter_at(message: MessageCodec) -> int:
    return [s.name for s in message.signals].index("Counter")


def _reading(message: MessageCodec, row: list) -> tuple[tuple, int]:
    """``row`` (every signal) as the store takes it: the values but Counter, and the Counter."""
    at = _counter_at(message)
    return tuple(row[:at] + row[at + 1 :]), int(row[at])


def _mid_row(message: MessageCodec, counter: int) -> list:
    return [
        counter if s.name == "Counter" else (s.raw_min + s.raw_max) // 2 * s.scale + s.offset
        for s in message.signals
    ]


def test_readings_and_whole_rows_come_out_in_the_order_sent(codec):
    store, rows = FrameStore(), []
    names = ["TorqueBridge", "RadarSpeed", "TorqueBridge", None, "WheelPickup", "TorqueBridge", None]
    for i, name in enumerate(names):
        timestamp = 1_700_000_000 + i * 1e-3 + 1e-7
        if name is None:  # an error frame, sent whole
            row = (timestamp, 0, False, False, True, 8, 0)
            store.add_row(row)
        else:
            message = codec[name]
            values = _mid_row(message, i % 16)
            store.add_reading(message, _counter_at(message), *_reading(message, values), timestamp)
            row = (
                timestamp,
                message.frame_id,
                False,
                False,
                False,
                message.length,
                message.pack_values(values),
            )
        rows.append(row)
    assert store.count == len(names)
    batch, expected = store.take(), frames_from_rows(rows)
    for column in expected.__dataclass_fields__:
        assert getattr(batch, column).tolist() == getattr(expected, column).tolist(), column
    assert store.count == 0 and store.refused is None and len(store.take()) == 0


def test_a_frame_that_cannot_be_encoded_ends_the_batch_with_the_error_pack_values_gives(codec):
    store = FrameStore()
    torque, radar = codec["TorqueBridge"], codec["RadarSpeed"]
    bad = _mid_row(radar, 2)
    bad[[s.name for s in radar.signals].index("Quality")] = 101  # above the DBC's 100
    for i, (message, row) in enumerate(
        [(torque, _mid_row(torque, 0)), (torque, _mid_row(torque, 1)), (radar, bad)]
    ):
        store.add_reading(message, _counter_at(message), *_reading(message, row), 1.0 + i)
    store.add_reading(torque, _counter_at(torque), *_reading(torque, _mid_row(torque, 3)), 4.0)
    batch = store.take()
    assert batch.t_ns.tolist() == [1_000_000_000, 2_000_000_000]
    with pytest.raises(EncodeError) as expected:
        radar.pack_values(bad)
    assert isinstance(store.refused, EncodeError) and str(store.refused) == str(expected.value)
    assert "RadarSpeed.Quality" in str(store.refused)
    store.add_reading(torque, _counter_at(torque), *_reading(torque, _mid_row(torque, 4)), 5.0)
    assert len(store.take()) == 1 and store.refused is None


def test_a_value_that_is_not_a_number_is_refused_as_pack_values_refuses_it(codec):
    store, radar = FrameStore(), codec["RadarSpeed"]
    row = _mid_row(radar, 0)
    values, counter = _reading(radar, row)
    values = (values[0], "2.0", *values[2:])  # numpy would read the string as a number; the codec must not
    store.add_reading(radar, _counter_at(radar), *_reading(radar, _mid_row(radar, 1)), 1.0)
    store.add_reading(radar, _counter_at(radar), values, counter, 2.0)
    assert len(store.take()) == 1
    assert "not a finite number" in str(store.refused)


def test_values_numpy_would_read_differently_are_packed_one_by_one_with_the_same_result(codec):
    radar = codec["RadarSpeed"]
    plain = _mid_row(radar, 5)
    numpy_scalars = [np.float32(v) if isinstance(v, float) else np.int64(v) for v in plain]
    store = FrameStore()
    for row in (plain, numpy_scalars):
        store.add_reading(radar, _counter_at(radar), *_reading(radar, row), 1.0)
    assert store.take().data.tolist() == [list(radar.pack_values(plain).to_bytes(8, "little"))] * 2
    huge = _mid_row(radar, 6)
    huge[0] = 10**400  # an int past a double's range
    store.add_reading(radar, _counter_at(radar), *_reading(radar, huge), 2.0)
    with pytest.raises(EncodeError) as expected:
        radar.pack_values(huge)
    assert len(store.take()) == 0 and str(store.refused) == str(expected.value)


def test_a_reading_with_too_few_values_is_refused_when_it_is_sent(codec):
    store, radar = FrameStore(), codec["RadarSpeed"]
    values, counter = _reading(radar, _mid_row(radar, 0))
    with pytest.raises(EncodeError) as expected:
        radar.pack_values([*values[1:], counter])
    with pytest.raises(EncodeError) as refused:
        store.add_reading(radar, _counter_at(radar), values[1:], counter, 1.0)
    assert str(refused.value) == str(expected.value) and store.count == 0


@settings(max_examples=500, deadline=None)
@given(st.lists(st.floats(0.0, 4.0e9, allow_nan=False), max_size=30))
def test_timestamps_become_the_nanoseconds_round_gives(seconds):
    assert timestamps_ns(seconds).tolist() == [round(t * 1e9) for t in seconds]
