"""Bus load of the DBC: bits per frame by hand, and the budget."""

from __future__ import annotations

import cantools
import pytest

from bridge.busload import bus_load, frame_bits
from model.errors import ParameterError


@pytest.mark.parametrize(
    ("dlc", "bits"),
    [
        # 44 overhead + 8 n data + 3 IFS + floor((34 + 8 n - 1) / 4) stuff bits
        (0, 44 + 0 + 3 + 8),  # 33 / 4 -> 8
        (1, 44 + 8 + 3 + 10),  # 41 / 4 -> 10
        (8, 44 + 64 + 3 + 24),  # 97 / 4 -> 24: 135 bits, the textbook worst case
    ],
)
def test_frame_bits(dlc, bits):
    assert frame_bits(dlc) == bits


def test_frame_bits_rejects_fd_lengths():
    with pytest.raises(ParameterError, match="dlc=9"):
        frame_bits(9)


def test_lgp30_bus_load_within_budget():
    load = bus_load()
    # 1 ms + 100 ms + 10 ms + 10 ms + 100 ms + 1000 ms messages, all 8 bytes (135 bits)
    frames_per_s = 1000 + 10 + 100 + 100 + 10 + 1
    assert load.bitrate == 500_000
    assert load.frames_per_s == pytest.approx(frames_per_s)
    assert load.bits_per_s == pytest.approx(135 * frames_per_s)
    assert load.fraction == pytest.approx(135 * frames_per_s / 500_000)
    assert load.fraction <= 0.5


def test_bitrate_override_and_other_databases():
    db = cantools.database.load_string(
        'VERSION ""\nBU_: A\nBO_ 1 M: 2 A\n SG_ S : 0|8@1+ (1,0) [0|255] "" A\n'
        'BA_DEF_ BO_ "GenMsgCycleTime" INT 0 65535;\nBA_ "GenMsgCycleTime" BO_ 1 20;\n',
        database_format="dbc",
    )
    load = bus_load(db, bitrate=125_000)
    assert load.frames_per_s == pytest.approx(50)
    assert load.fraction == pytest.approx(50 * frame_bits(2) / 125_000)
    with pytest.raises(ParameterError, match="bitrate=0"):
        bus_load(db, bitrate=0)
