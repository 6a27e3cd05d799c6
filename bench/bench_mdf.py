"""Bench MF4: ``lgp30 analyze FILE.mf4`` beside asammdf's own ``MDF.extract_bus_logging`` on the same file.

The file is MDF 4 raw CAN bus logging (``CAN_DataFrame``, as CANedge and python-can's ``MF4Writer``
write) of a real emulator run tiled to :data:`FRAMES` frames (:mod:`bench.recordings`), written by
:func:`daq.mdfio.writer.write_mdf`. Timed in the same process, in turns (a, b, a, b ...):

- ``analyze``: ``lgp30 analyze FILE.mf4 --json`` through ``daq.cli.main``: open, read the
  channel group arrays, decode, windows, model comparison, summary (the whole command, without the
  interpreter's start);
- ``asammdf``: ``MDF(FILE)`` + ``extract_bus_logging({"CAN": [(lgp30.dbc, 0)]})``: open and decode
  every signal of the DBC (no windows, no model).

Run: ``.venv/bin/python -m bench.bench_mdf [--quick]``; prints the rates and their ratio as JSON.
"""

from __future__ import annotations

import contextlib
import io
import json

import daq.cli
from bench.measure import interleaved, json_main
from bench.recordings import CACHE_DIR, load_source, source_recording, tiled_recording
from daq.analyze import frames_of
from daq.cli._sinks import DBC_FILE
from daq.mdfio.writer import write_mdf
from daq.records import FrameBatch

FRAMES = 1_000_000


def mdf_recording(n_frames: int) -> str:
    """The tiled run of ``n_frames`` frames as an MF4 of raw bus logging (made once, cached)."""
    path = CACHE_DIR / f"tiled-{n_frames}.mf4"
    if not path.exists():
        batches, reader = frames_of(tiled_recording(load_source(source_recording()), n_frames))
        frames = FrameBatch.concat(list(batches))
        reader.close()
        write_mdf(path, frames, {}, None)
    return str(path)


def analyze_mf4(path: str) -> int:
    """``lgp30 analyze PATH --json`` in-process; the frames it received."""
    out = io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(io.StringIO()):
        status = daq.cli.main(["analyze", path, "--json", "--scenario", "26kn-15pct-12kmh"])
    if status != 0:
        raise RuntimeError(f"lgp30 analyze {path} exited {status}")
    return json.loads(out.getvalue())["frames_received"]


def asammdf_extract(path: str) -> int:
    """asammdf: open ``path`` and decode it with the DBC; the number of decoded signal samples."""
    from asammdf import MDF

    with MDF(path) as mdf:
        extracted = mdf.extract_bus_logging({"CAN": [(str(DBC_FILE), 0)]})
        try:
            return sum(group.channel_group.cycles_nr for group in extracted.groups)
        finally:
            extracted.close()


def run(quick: bool = False) -> dict:
    """Frames/s of both on the same file (median of interleaved runs) and their ratio."""
    frames = 300_000 if quick else FRAMES
    path = mdf_recording(frames)
    received = analyze_mf4(path)  # warm the caches (file, imports) before timing
    decoded_frames = asammdf_extract(path)
    timings = interleaved(
        {"analyze": lambda: analyze_mf4(path), "asammdf": lambda: asammdf_extract(path)},
        repeats=3 if quick else 5,
    )
    analyze_rate = received / timings["analyze"].wall_s
    asammdf_rate = received / timings["asammdf"].wall_s
    return {
        "frames": received,
        "asammdf_decoded_frames": decoded_frames,
        "analyze_mf4_frames_per_s": analyze_rate,
        "analyze_mf4_frames_per_cpu_s": received / timings["analyze"].cpu_s,
        "asammdf_extract_frames_per_s": asammdf_rate,
        "asammdf_extract_frames_per_cpu_s": received / timings["asammdf"].cpu_s,
        "ratio": analyze_rate / asammdf_rate,
        "repeats": timings["analyze"].runs,
    }


def main() -> None:
    json_main(run, __doc__, "300 k frames, 3 repeats")


if __name__ == "__main__":
    main()
