"""A shipped run's frames as python-can messages and as asammdf would write them directly."""

from __future__ import annotations

import json
from datetime import UTC, datetime
from pathlib import Path

import can
import numpy as np
import pytest

from daq.mcapio import RecordingReader
from daq.records import FrameBatch

RUN = Path(__file__).resolve().parents[2] / "recordings" / "26kn-15pct-12kmh.mcap"
#: the figures a file of the same frames must analyse to (``lgp30 analyze --json`` keys)
FIGURES = (
    "tractive_force_kn_mean",
    "slip_mean",
    "frames_received",
    "frames_lost",
    "mobility",
    "distance_m",
)


@pytest.fixture(scope="session")
def run_frames() -> FrameBatch:
    reader = RecordingReader(RUN)
    try:
        return FrameBatch.concat(list(reader.iter_frames(1 << 20)))
    finally:
        reader.close()


@pytest.fixture(scope="session")
def run_figures() -> dict:
    summary = json.loads(RUN.with_suffix(".json").read_text())
    return {key: summary[key] for key in FIGURES}


def _messages(frames: FrameBatch, shift_s: float = 0.0, channel: object = "vcan0") -> list[can.Message]:
    """``frames`` as received python-can messages, ``timestamp = t_ns / 1e9 + shift_s``."""
    return [
        can.Message(
            timestamp=t / 1e9 + shift_s,
            arbitration_id=int(can_id),
            is_extended_id=bool(ext),
            dlc=int(dlc),
            data=bytes(row[:dlc]),
            channel=channel,
        )
        for t, can_id, ext, dlc, row in zip(
            frames.t_ns.tolist(),
            frames.arbitration_id,
            frames.is_extended,
            frames.dlc,
            frames.data,
            strict=True,
        )
    ]


def _write_with_asammdf(path: Path, frames: FrameBatch, bus_channel: int = 1) -> None:
    """``frames`` as an MDF 4.10 CAN_DataFrame group, written with asammdf's public API alone.

    Relative times are computed from integer ns against a start on a whole second, as CANedge does.
    """
    from asammdf import MDF, Signal, Source

    start_s = int(frames.t_ns[0]) // 10**9
    n = len(frames)
    records = np.zeros(
        n,
        dtype=[
            ("CAN_DataFrame.BusChannel", "u1"),
            ("CAN_DataFrame.ID", "<u4"),
            ("CAN_DataFrame.IDE", "u1"),
            ("CAN_DataFrame.DLC", "u1"),
            ("CAN_DataFrame.DataLength", "u1"),
            ("CAN_DataFrame.DataBytes", "u1", (8,)),
        ],
    )
    records["CAN_DataFrame.BusChannel"] = bus_channel
    records["CAN_DataFrame.ID"] = frames.arbitration_id
    records["CAN_DataFrame.IDE"] = frames.is_extended
    records["CAN_DataFrame.DLC"] = frames.dlc
    records["CAN_DataFrame.DataLength"] = frames.dlc
    records["CAN_DataFrame.DataBytes"] = frames.data
    mdf = MDF(version="4.10")
    mdf.header.start_time = datetime.fromtimestamp(start_s, UTC)
    source = Source(
        name="CAN1", path="CAN1", comment="", source_type=Source.SOURCE_BUS, bus_type=Source.BUS_TYPE_CAN
    )
    mdf.append(
        Signal(
            samples=records,
            timestamps=(frames.t_ns - start_s * 10**9) / 1e9,
            name="CAN_DataFrame",
            source=source,
            flags=Signal.Flags.no_flags,
        ),
        acq_name="CAN1",
        acq_source=source,
    )
    mdf.save(path, overwrite=True)
    mdf.close()


@pytest.fixture
def as_messages():
    """``as_messages(frames, shift_s=0.0, channel="vcan0")``: frames as received python-can messages."""
    return _messages


@pytest.fixture
def asammdf_file():
    """``asammdf_file(path, frames, bus_channel=1)``: frames written as MDF with asammdf alone."""
    return _write_with_asammdf
