"""Generated damage of a shipped recording that used to give silently wrong results (issue 13).

``.venv/bin/python -m bench.trust_damage``: 10 random swaps of two raw-frame chunks (analysed
through ``lgp30 analyze``: the run's distance, no frame lost, the disorder said), the 64 one-bit
flips of the Header record's length (every frame read, the damage said) and one-digit changes of
four calibration values (each reported as a checksum mismatch). Prints one line per class.
"""

from __future__ import annotations

import io
import json
import os
import random
import struct
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "reliability"))

from damage_harness import SAMPLE, frame_chunk_spans, swapped

from daq.mcapio import RecordingReader

CALIBRATION_KEYS = (
    "bridge_sensitivity_mv_v_per_nm",
    "pickup_gear_ratio",
    "radar_pulses_per_m",
    "pickup_teeth",
)


def _analyze(blob: bytes, folder: str) -> tuple[dict, str]:
    path = os.path.join(folder, "damaged.mcap")
    Path(path).write_bytes(blob)
    done = subprocess.run(
        [sys.executable, "-m", "daq", "analyze", path, "--json"], capture_output=True, text=True, check=True
    )
    return json.loads(done.stdout), done.stderr


def swaps(data: bytes, full: dict, folder: str, n: int = 10) -> str:
    rng, spans, ok = random.Random(13), frame_chunk_spans(data), 0
    for _ in range(n):
        i, j = sorted(rng.sample(range(len(spans)), 2))
        summary, err = _analyze(swapped(data, spans[i], spans[j]), folder)
        ok += (
            summary["distance_m"] == full["distance_m"]
            and summary["frames_lost"] == 0
            and summary["damage"]["chunks_out_of_order"] > 0
            and "out of time order" in err
        )
    return f"chunk swaps: {ok}/{n} give {full['distance_m']} m, 0 frames lost, and say so"


def header_flips(data: bytes, full: dict) -> str:
    ok = 0
    for bit in range(64):
        damaged = bytearray(data)
        (length,) = struct.unpack_from("<Q", damaged, 9)
        struct.pack_into("<Q", damaged, 9, length ^ (1 << bit))
        with RecordingReader(io.BytesIO(bytes(damaged))) as reader:
            frames = sum(len(b) for b in reader.iter_frames())
            ok += frames == full["frames_received"] and not reader.report.complete
    return f"header length bit flips: {ok}/64 read all {full['frames_received']} frames and report the damage"


def calibration_digits(data: bytes, folder: str) -> list[str]:
    lines, ok = [], 0
    with RecordingReader(SAMPLE) as reader:
        calibration = reader.metadata["calibration"]
    for key in CALIBRATION_KEYS:
        value = calibration[key].encode()
        entry = struct.pack("<I", len(key)) + key.encode() + struct.pack("<I", len(value))
        pos = next(i for i, c in enumerate(value) if chr(c) in "123456789")
        changed = value[:pos] + (b"7" if value[pos : pos + 1] != b"7" else b"3") + value[pos + 1 :]
        summary, err = _analyze(data.replace(entry + value, entry + changed), folder)
        status = summary["damage"]["metadata"]["calibration"]
        ok += status == "mismatch" and "does not match its checksum" in err
        lines.append(
            f"  {key}: {value.decode()} -> {changed.decode()}: force {summary['tractive_force_kn_mean']} kN,"
            f" slip {summary['slip_mean']}: {status}"
        )
    return [f"one-digit calibration changes: {ok}/{len(CALIBRATION_KEYS)} reported as a mismatch", *lines]


def main() -> None:
    data = SAMPLE.read_bytes()
    full = json.loads(SAMPLE.with_suffix(".json").read_text())
    with tempfile.TemporaryDirectory() as folder:
        print(swaps(data, full, folder))
        print(header_flips(data, full))
        print("\n".join(calibration_digits(data, folder)))


if __name__ == "__main__":
    main()
