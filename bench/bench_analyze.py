"""Bench P1: ``lgp30 analyze`` frames/s on a >= 1 M-frame recording against the naive loop; peak memory.

The recordings are tiled from a real emulator run (:mod:`bench.recordings`). ``lgp30 analyze FILE``
runs in-process (``daq.cli.main``, output discarded: the command's whole path, file to summary,
without the interpreter's start) and, for the memory, as a command in a subprocess (its peak RSS
and wall time including start-up). The naive loop reads the same file with mcap-python
(``iter_decoded_messages`` = ``iter_messages`` + the ROS 2 CDR decoder), builds a ``can.Message``
and calls cantools ``decode_message`` per frame; it does less than the analysis (no windows, no
model) and runs on the first :data:`NAIVE_FRAMES` frames, its rate extrapolated.
Run: ``.venv/bin/python -m bench.bench_analyze [--quick]``.
"""

from __future__ import annotations

import contextlib
import io
import json

import can
import cantools
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

import daq.cli
from bench.measure import interleaved, json_main, run_measured
from bench.recordings import LGP30, load_source, source_recording, tiled_recording
from daq.cli._sinks import DBC_FILE

FRAMES = 1_000_000
BIG_FRAMES = 10_000_000
NAIVE_FRAMES = 100_000


def naive_loop(path: str, limit: int) -> int:
    """Frames decoded the naive way (mcap-python, can.Message, cantools per frame); returns the count."""
    db = cantools.database.load_file(str(DBC_FILE))
    count = 0
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        topics = [c.topic for c in summary.channels.values() if c.topic.startswith("/can/")]
        for _, _, message, frame in reader.iter_decoded_messages(topics=topics):
            msg = can.Message(
                timestamp=message.log_time / 1e9,
                arbitration_id=frame.id,
                is_extended_id=frame.is_extended,
                is_remote_frame=frame.is_rtr,
                is_error_frame=frame.is_error,
                dlc=frame.dlc,
                data=bytes(frame.data[: frame.dlc]),
            )
            with contextlib.suppress(KeyError, cantools.database.errors.DecodeError):
                db.decode_message(msg.arbitration_id, msg.data)
            count += 1
            if count >= limit:
                break
    return count


def analyze_in_process(path: str) -> dict:
    """``lgp30 analyze PATH --json`` through ``daq.cli.main``; the summary it printed."""
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        status = daq.cli.main(["analyze", path, "--json"])
    if status != 0:
        raise RuntimeError(f"lgp30 analyze {path} exited {status}")
    return json.loads(out.getvalue())


def run(quick: bool = False) -> dict:
    """Throughput on 1 M frames (median of runs interleaved with the naive loop); RSS at 1 M and 10 M."""
    source = load_source(source_recording())
    small = str(tiled_recording(source, FRAMES))
    big_frames = 3_000_000 if quick else BIG_FRAMES
    big = str(tiled_recording(source, big_frames))
    naive_frames = 20_000 if quick else NAIVE_FRAMES
    summary = analyze_in_process(small)  # warm the caches (file, imports) before timing
    frames = summary["frames_received"]
    timings = interleaved(
        {"analyze": lambda: analyze_in_process(small), "naive": lambda: naive_loop(small, naive_frames)},
        repeats=3 if quick else 5,
    )
    memory = {
        label: run_measured([str(LGP30), "analyze", path, "--json"])
        for label, path in (("small", small), ("big", big))
    }
    start_up = run_measured([str(LGP30), "--help"])
    analyze_rate = frames / timings["analyze"].wall_s
    naive_rate = naive_frames / timings["naive"].wall_s
    return {
        "frames": frames,
        "analyze_frames_per_s": analyze_rate,
        "analyze_frames_per_cpu_s": frames / timings["analyze"].cpu_s,
        "naive_frames": naive_frames,
        "naive_frames_per_s": naive_rate,
        "naive_frames_per_cpu_s": naive_frames / timings["naive"].cpu_s,
        "speedup": analyze_rate / naive_rate,
        "speedup_cpu": (frames / timings["analyze"].cpu_s) / (naive_frames / timings["naive"].cpu_s),
        "repeats": timings["analyze"].runs,
        "big_frames": big_frames,
        "rss_small_mib": memory["small"]["max_rss_kib"] / 1024,
        "rss_big_mib": memory["big"]["max_rss_kib"] / 1024,
        "cli_small_wall_s": memory["small"]["wall_s"],
        "cli_big_wall_s": memory["big"]["wall_s"],
        "cli_big_frames_per_s": big_frames / memory["big"]["wall_s"],
        "cli_start_up_s": start_up["wall_s"],
    }


def main() -> None:
    json_main(run, __doc__, "3 M frames for the memory, fewer repeats")


if __name__ == "__main__":
    main()
