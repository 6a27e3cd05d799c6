"""``lgp30 run`` in fast mode: the direct hand-over gives the frames python-can's virtual bus gives."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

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
