"""Hand-built frame and window batches for the recording tests."""

from __future__ import annotations

import itertools
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from bridge.codec import default_codec
from daq.records import VERDICTS, FrameBatch, WindowBatch

DBC = Path(__file__).resolve().parents[2] / "bridge" / "lgp30.dbc"


def frames_every_combination() -> FrameBatch:
    """Every (extended, remote, error) flag combination with every DLC 0..8, 1 ms apart."""
    rows = list(itertools.product([False, True], [False, True], [False, True], range(9)))
    n = len(rows)
    data = np.zeros((n, 8), np.uint8)
    for i, (*_, dlc) in enumerate(rows):
        data[i, :dlc] = np.arange(1, dlc + 1, dtype=np.uint8) * (i + 1)
    return FrameBatch(
        t_ns=np.arange(n, dtype=np.int64) * 1_000_000 + 5,
        arbitration_id=np.array(
            [0x1FFFFFFF if ext else 0x7FF - i for i, (ext, *_) in enumerate(rows)], np.uint32
        ),
        is_extended=np.array([r[0] for r in rows]),
        is_remote=np.array([r[1] for r in rows]),
        is_error=np.array([r[2] for r in rows]),
        dlc=np.array([r[3] for r in rows], np.uint8),
        data=data,
    )


def bus_frames(n: int, period_ns: int = 819_000, seed: int = 7) -> FrameBatch:
    """``n`` frames of the DBC's messages at a bus-like rate, random in-range signal values."""
    rng = np.random.default_rng(seed)
    ids = rng.choice([0x100, 0x101, 0x110, 0x120, 0x130, 0x131], n, p=[0.82, 0.01, 0.08, 0.08, 0.008, 0.002])
    codec = default_codec()
    data = np.zeros((n, 8), np.uint8)
    for i, frame_id in enumerate(ids.tolist()):
        message = codec.by_id[frame_id]
        values = {s.name: rng.uniform(s.minimum, s.maximum) for s in message.signals}
        data[i] = np.frombuffer(message.encode(values), np.uint8)
    return FrameBatch(
        t_ns=np.arange(n, dtype=np.int64) * period_ns,
        arbitration_id=ids.astype(np.uint32),
        is_extended=np.zeros(n, bool),
        is_remote=np.zeros(n, bool),
        is_error=np.zeros(n, bool),
        dlc=np.full(n, 8, np.uint8),
        data=data,
    )


def windows(n: int, seed: int = 3) -> WindowBatch:
    """``n`` windows 100 ms apart with every pair of verdicts (n >= 16) and NaN where invalid."""
    rng = np.random.default_rng(seed)
    columns = {}
    for name in WindowBatch.column_names():
        if name.endswith(("_ok", "_valid")):
            columns[name] = rng.random(n) < 0.5
        else:
            columns[name] = rng.normal(size=n) * 1000
    columns["t_ns"] = np.arange(n, dtype=np.int64) * 100_000_000
    columns["slip"][~columns["slip_valid"]] = np.nan
    columns["verdict"] = (np.arange(n) % len(VERDICTS)).astype(np.uint8)
    columns["measured_verdict"] = (np.arange(n) // len(VERDICTS) % len(VERDICTS)).astype(np.uint8)
    columns["faults"] = rng.integers(0, 512, n).astype(np.uint32)
    return WindowBatch(**columns)


@pytest.fixture
def dbc_path() -> Path:
    return DBC


@pytest.fixture
def batches() -> SimpleNamespace:
    """The batch builders of this module (test modules cannot import conftest under importlib)."""
    return SimpleNamespace(every_combination=frames_every_combination, bus_frames=bus_frames, windows=windows)
