"""``lgp30 run`` in fast mode: the direct hand-over gives the frames python-can's virtual bus gives."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from bridge.codec import default_codec
from bridge.errors import EncodeError
from bridge.handover import HandOverBus
from bridge.publisher import Publisher
from daq.cli.run import _hand_on
from sensors.torque import TorqueBridgeReading

ROOT = Path(__file__).resolve().parents[2]


def run(tmp_path: Path, name: str, *extra: str) -> tuple[dict, bytes]:
    path = tmp_path / f"{name}.mcap"
    argv = ["run", "--distance", "15", "--record", str(path), "--no-decoded", "--json", *extra]
    done = subprocess.run(
        [sys.executable, "-m", "daq", *argv], capture_output=True, text=True, cwd=ROOT, timeout=300
    )
    assert done.returncode == 0, done.stderr
    summary = json.loads(done.stdout)
    assert summary.pop("recording") == str(path)
    return summary, path.read_bytes()


def test_hand_over_and_virtual_bus_give_the_same_summary_and_recording(tmp_path: Path) -> None:
    direct, direct_bytes = run(tmp_path, "direct")
    over_bus, bus_bytes = run(tmp_path, "bus", "--via-bus")
    assert direct["frames_received"] == direct["truth"]["frames_sent"] > 5_000
    assert direct == over_bus
    assert direct_bytes == bus_bytes


class _Taker:
    """Stands in for the logger's pipeline: keeps the batches handed to it."""

    def __init__(self) -> None:
        self.batches: list = []

    def process(self, frames) -> None:
        self.batches.append(frames)


def test_a_frame_that_cannot_be_encoded_ends_the_run_after_the_frames_before_it_are_handed_on() -> None:
    bus, taker = HandOverBus("refused"), _Taker()
    publisher = Publisher(bus, realtime=False, codec=default_codec(), epoch_ns=0)
    for k, count in enumerate([0, 1, 1 << 23, 3]):  # 2**23 is past the 24-bit signed BridgeCounts
        publisher.send_reading(
            "TorqueBridge", TorqueBridgeReading(count, False, False, False, 10.0, 28.5), k * 1_000_000
        )
    refused = r"TorqueBridge\.BridgeCounts: value 8388608 is outside the DBC range"
    with pytest.raises(EncodeError, match=refused):
        _hand_on(bus, taker)
    assert [len(b) for b in taker.batches] == [2]
    bus.shutdown()
