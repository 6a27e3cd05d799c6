"""Bench P5: ``lgp30 replay`` at 1x, timing against the recorded timestamps, beside ``can.player``.

Both players send onto a python-can virtual bus whose sender stamps each frame with the wall clock
at send (``preserve_timestamps=False``); the frames are read back after the run. For frame ``k``,
the schedule offset is ``(sent_k - sent_0) - (recorded_k - recorded_0)`` and the timing error its
distance from the median offset (the origin of a schedule is arbitrary; a drift or a late frame
shows): p50/p99 of the error, and the span played against the span recorded. ``lgp30 replay`` is
:func:`daq.replay.replay` on the MCAP recording (what the command runs; its own lateness statistics
are given too); the baseline is ``python -m can.player`` (its ``main``, run in this process so that
its virtual bus reaches ours) on the same frames written to a BLF log by ``can.Logger``.
Run: ``.venv/bin/python -m bench.bench_replay [--quick]``.
"""

from __future__ import annotations

import contextlib
import io
import sys
import time
from pathlib import Path
from unittest import mock

import can
import can.player
import numpy as np

from bench.measure import json_main
from bench.recordings import CACHE_DIR, load_source, source_recording, tiled_recording
from bridge.bus import open_bus
from daq.mcapio import RecordingReader
from daq.replay import open_frames, replay

#: recorded span replayed by lgp30 replay, and by can.player [s]
SPAN_S, BASELINE_SPAN_S = 120.0, 30.0


def _received(bus: can.BusABC) -> np.ndarray:
    stamps = []
    while (message := bus.recv(timeout=0)) is not None:
        stamps.append(message.timestamp)
    return np.asarray(stamps)


def _errors(sent_s: np.ndarray, recorded_ns: np.ndarray) -> dict:
    """Timing error of each send against the recording [ms], and the spans [s]."""
    sent_ns = np.round((sent_s - sent_s[0]) * 1e9).astype(np.int64)
    recorded = recorded_ns[: sent_ns.size] - recorded_ns[0]
    offset = sent_ns - recorded
    error = np.abs(offset - np.median(offset))
    return {
        "frames": int(sent_ns.size),
        "error_p50_ms": float(np.percentile(error, 50)) / 1e6,
        "error_p99_ms": float(np.percentile(error, 99)) / 1e6,
        "error_max_ms": float(error.max()) / 1e6,
        "played_s": sent_ns[-1] / 1e9,
        "recorded_s": recorded[-1] / 1e9,
    }


def _buses(tag: str) -> tuple[str, can.BusABC, can.BusABC]:
    channel = f"bench-replay-{tag}-{time.monotonic_ns()}"
    return channel, open_bus("virtual", channel, preserve_timestamps=False), open_bus("virtual", channel)


def lgp30_replay(path: Path, span_s: float) -> tuple[dict, np.ndarray]:
    """:func:`daq.replay.replay` of ``span_s`` recorded seconds at 1x; its stats and the send stamps."""
    _, sender, receiver = _buses("lgp30")
    try:
        stats = replay(open_frames(path), sender, rate=1.0, end_s=span_s)
        return stats.as_dict(), _received(receiver)
    finally:
        sender.shutdown()
        receiver.shutdown()


def write_blf(path: Path, span_s: float, target: Path) -> Path:
    """The first ``span_s`` recorded seconds of ``path`` as a BLF log (once)."""
    if not target.exists():
        frames = open_frames(path)
        first = None
        with can.Logger(str(target)) as log:
            for message in frames:
                first = message.timestamp if first is None else first
                if message.timestamp - first > span_s:
                    break
                log.on_message_received(message)
    return target


def can_player(log: Path) -> np.ndarray:
    """``python -m can.player -i virtual -c CH LOG`` (its main, in this process); the send stamps."""
    channel = f"bench-replay-canplayer-{time.monotonic_ns()}"
    receiver = open_bus("virtual", channel)
    argv = ["can.player", "-i", "virtual", "-c", channel, str(log)]
    try:
        with mock.patch.object(sys, "argv", argv), contextlib.redirect_stdout(io.StringIO()):
            can.player.main()
        return _received(receiver)
    finally:
        receiver.shutdown()


def run(quick: bool = False) -> dict:
    """lgp30 replay of :data:`SPAN_S` (10 s quick) and can.player of :data:`BASELINE_SPAN_S` (10 s)."""
    span, baseline_span = (10.0, 10.0) if quick else (SPAN_S, BASELINE_SPAN_S)
    path = tiled_recording(load_source(source_recording()), 1_000_000)
    with RecordingReader(path) as reader:
        recorded_ns = np.concatenate([batch.t_ns for batch in reader.iter_frames()])
    stats, sent = lgp30_replay(path, span)
    ours = _errors(sent, recorded_ns)
    log = write_blf(path, baseline_span, CACHE_DIR / f"replay-{baseline_span:g}s.blf")
    theirs = _errors(can_player(log), recorded_ns)
    return {"lgp30_replay": {**ours, "player_stats": stats}, "can_player": theirs}


def main() -> None:
    json_main(run, __doc__, "10 s of each")


if __name__ == "__main__":
    main()
