"""Benchmark inputs: a real emulator recording, tiled with shifted timestamps to any number of frames.

The source is one ``lgp30 run --record`` of the default scenario (its frames, derived windows and
metadata). A tiled copy repeats its frames and windows ``k`` times, tile ``k`` shifted by ``k`` spans
of the source, written second by second through :class:`daq.mcapio.Recorder` in message time as a
live run writes them. Files live under :data:`CACHE_DIR` (never in the tree) and are reused while
the code that wrote them is the same: the folder is named by a fingerprint of the package's sources
(:func:`code_fingerprint`), so a recording of an older format is never read back.
"""

from __future__ import annotations

import hashlib
import os
import subprocess
import sys
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from daq.cli._sinks import DBC_FILE
from daq.mcapio import Recorder, RecordingReader
from daq.records import FrameBatch, WindowBatch
from model.constants import NS_PER_S

#: the package folders and the kinds of file in them that decide what a recording holds
CODE = ("daq", "sensors", "bridge", "model")
CODE_SUFFIXES = (".py", ".dbc", ".toml", ".msg")


def code_fingerprint() -> str:
    """SHA-256 (first 12 hex digits) of the package's sources and data files, paths included."""
    root = Path(__file__).resolve().parents[1]
    digest = hashlib.sha256()
    for path in sorted(p for name in CODE for p in (root / name).rglob("*") if p.suffix in CODE_SUFFIXES):
        digest.update(str(path.relative_to(root)).encode() + b"\0" + path.read_bytes())
    return digest.hexdigest()[:12]


CACHE_DIR = Path(os.environ.get("LGP30_BENCH_DIR", "/tmp/lgp30-bench")) / code_fingerprint()
LGP30 = Path(sys.executable).with_name("lgp30")


@dataclass(frozen=True)
class SourceRun:
    """All frames and windows of the source recording, with its metadata and time span [ns]."""

    frames: FrameBatch
    windows: WindowBatch
    metadata: dict[str, dict[str, str]]
    span_ns: int


def source_recording() -> Path:
    """Record one emulator run of the default scenario (``lgp30 run --record``) once; the path."""
    path = CACHE_DIR / "source.mcap"
    if not path.exists():
        CACHE_DIR.mkdir(parents=True, exist_ok=True)
        partial = path.with_suffix(".partial.mcap")
        subprocess.run(
            [str(LGP30), "run", "--record", str(partial), "--force", "--json"],
            check=True,
            stdout=subprocess.DEVNULL,
        )
        partial.rename(path)
    return path


def load_source(path: Path) -> SourceRun:
    """Read the whole source recording into memory (it is small: ~10^5 frames)."""
    with RecordingReader(path) as reader:
        frames = FrameBatch.concat(list(reader.iter_frames()))
        windows = WindowBatch.concat(list(reader.iter_windows()))
        metadata = {k: v for k, v in reader.metadata.items() if k != "lgp30"}
    span = int(frames.t_ns[-1] - frames.t_ns[0]) + NS_PER_S // 1000
    return SourceRun(frames, windows, metadata, span)


def _shifted(
    batch: FrameBatch | WindowBatch, start: int, stop: int, offset_ns: int
) -> FrameBatch | WindowBatch:
    part = batch.slice(start, stop)
    return replace(part, t_ns=part.t_ns + np.int64(offset_ns))


def tiled_recording(source: SourceRun, n_frames: int) -> Path:
    """A recording of at least ``n_frames`` frames tiled from ``source`` (built once, then reused)."""
    path = CACHE_DIR / f"tiled-{n_frames}.mcap"
    if path.exists():
        return path
    frames, windows = source.frames, source.windows
    edges = np.arange(frames.t_ns[0], frames.t_ns[-1] + NS_PER_S, NS_PER_S)
    frame_cuts = [*np.searchsorted(frames.t_ns, edges).tolist(), len(frames)]
    window_cuts = [*np.searchsorted(windows.t_ns, edges).tolist(), len(windows)]
    seconds = list(zip(frame_cuts, frame_cuts[1:], window_cuts, window_cuts[1:], strict=False))
    partial = path.with_suffix(".partial.mcap")
    with Recorder(
        partial, can_channel="virtual", dbc_path=DBC_FILE, metadata=source.metadata, overwrite=True
    ) as recorder:
        for tile in range(-(-n_frames // len(frames))):
            offset = tile * source.span_ns
            for f0, f1, w0, w1 in seconds:
                recorder.write_frames(_shifted(frames, f0, f1, offset))
                if w1 > w0:
                    recorder.write_windows(_shifted(windows, w0, w1, offset))
    partial.rename(path)
    return path
