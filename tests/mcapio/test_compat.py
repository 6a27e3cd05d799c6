"""Files of other writers read by ours; our files checked by Rerun's MCAP tools."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
from mcap.writer import CompressionType
from mcap.writer import Writer as McapWriter
from mcap_ros2._dynamic import serialize_dynamic
from mcap_ros2.writer import Writer as Ros2Writer

from daq import msg
from daq.mcapio import Recorder, RecordingReader
from daq.mcapio.msgdef import MessageRegistry
from daq.records import BusStatistics

RERUN = Path(sys.executable).parent / "rerun"
FRAME_SCHEMA = MessageRegistry(msg.definition_text).schema_text("can_msgs/msg/Frame")


def _frame(i: int, frame_id: str) -> dict:
    return {
        "header": {"stamp": {"sec": i // 1000, "nanosec": (i % 1000) * 1_000_000}, "frame_id": frame_id},
        "id": 0x100 + i % 7,
        "is_rtr": i % 3 == 0,
        "is_extended": i % 5 == 0,
        "is_error": i % 11 == 0,
        "dlc": i % 9,
        "data": bytes((i + k) % 256 for k in range(8)),
    }


def _write_ros2(path: Path, n: int, chunk_size: int, other_topic: bool) -> list[dict]:
    frames = [_frame(i, "can" + "x" * (i % 6)) for i in range(n)]  # frame_id lengths 3..8
    with open(path, "wb") as f:
        writer = Ros2Writer(f, chunk_size=chunk_size)
        schema = writer.register_msgdef("can_msgs/msg/Frame", FRAME_SCHEMA)
        time_schema = writer.register_msgdef("builtin_interfaces/msg/Time", "int32 sec\nuint32 nanosec\n")
        for i, frame in enumerate(frames):
            writer.write_message("/can/can0", schema, frame, log_time=i * 1_000_000)
            if other_topic and i % 10 == 0:
                writer.write_message("/clock", time_schema, {"sec": 0, "nanosec": i}, log_time=i * 1_000_000)
        writer.finish()
    return frames


def _assert_frames(path: Path, frames: list[dict]) -> None:
    with RecordingReader(path) as reader:
        batches = list(reader.iter_frames(batch_frames=100))
        assert reader.report.complete, reader.report
    assert [len(b) for b in batches][:-1] == [100] * (len(batches) - 1)
    t_ns = np.concatenate([b.t_ns for b in batches])
    data = np.concatenate([b.data for b in batches])
    assert t_ns.tolist() == [i * 1_000_000 for i in range(len(frames))]
    for name, field in (
        ("arbitration_id", "id"),
        ("is_remote", "is_rtr"),
        ("is_extended", "is_extended"),
        ("is_error", "is_error"),
        ("dlc", "dlc"),
    ):
        got = np.concatenate([getattr(b, name) for b in batches]).tolist()
        assert got == [f[field] for f in frames], name
    assert [bytes(row) for row in data] == [f["data"] for f in frames]


def test_reads_mcap_ros2_support_files_with_varying_frame_ids(tmp_path):
    path = tmp_path / "ros2.mcap"
    _assert_frames(path, _write_ros2(path, 2500, chunk_size=16_000, other_topic=True))


def test_reads_unchunked_files(tmp_path):
    path = tmp_path / "flat.mcap"
    frames = [_frame(i, "can0") for i in range(300)]
    encode = serialize_dynamic("can_msgs/msg/Frame", FRAME_SCHEMA)["can_msgs/msg/Frame"]
    with open(path, "wb") as f:
        writer = McapWriter(f, use_chunking=False, compression=CompressionType.NONE)
        writer.start(profile="ros2")
        schema_id = writer.register_schema("can_msgs/msg/Frame", "ros2msg", FRAME_SCHEMA.encode())
        channel_id = writer.register_channel("/can/can0", "cdr", schema_id)
        for i, frame in enumerate(frames):
            writer.add_message(channel_id, i * 1_000_000, encode(frame), i * 1_000_000)
        writer.finish()
    _assert_frames(path, frames)


def test_rerun_checks_and_converts_our_recording(tmp_path, dbc_path, batches):
    path = tmp_path / "rerun.mcap"
    with Recorder(path, dbc_path=dbc_path, scenario_toml="seed = 1\n") as recorder:
        recorder.write_frames(batches.bus_frames(4000))
        recorder.write_windows(batches.windows(30))
        recorder.write_bus_statistics(1_000_000_000, BusStatistics())
    check = subprocess.run(
        [RERUN, "mcap", "check", "--full", path], capture_output=True, text=True, timeout=60
    )
    assert check.returncode == 0, check.stdout + check.stderr
    rows = [
        line
        for line in check.stdout.splitlines()
        if "/" in line and line.split()[0] in {"ok", "warn", "error"}
    ]
    assert len(rows) == 1 + 6 + 4 and all(line.split()[0] == "ok" for line in rows), check.stdout
    rrd = tmp_path / "out.rrd"
    convert = subprocess.run(
        [RERUN, "mcap", "convert", path, "-o", rrd], capture_output=True, text=True, timeout=60
    )
    assert convert.returncode == 0, convert.stderr
    verify = subprocess.run([RERUN, "rrd", "verify", rrd], capture_output=True, text=True, timeout=60)
    assert verify.returncode == 0, verify.stdout + verify.stderr
