"""Offline analysis: a recording through the very same pipeline as the live logger, streamed.

Our MCAP recordings carry their calibration and site set-up as metadata, so the analysis reproduces
the live run's numbers exactly. Other inputs (an MCAP from another writer, python-can log formats:
ASC, BLF, candump .log ...) need the set-up from the command line.
"""

from __future__ import annotations

import os
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import can

from bridge.frames import FrameBatch, frames_from_messages
from daq.calibration import Calibration
from daq.comparison import ModelComparison, SiteSetup
from daq.mcapio import ReadReport, RecordingReader
from daq.pipeline import Pipeline, Sink
from daq.records import WindowBatch
from model.errors import Lgp30Error, ParameterError

#: python-can log formats read through ``can.LogReader``
CAN_LOG_SUFFIXES = (".asc", ".blf", ".log", ".csv", ".trc", ".mf4")


class NothingReadableError(Lgp30Error):
    """Not a single frame could be read from the input (exit status 1: the input, not the usage)."""

    exit_code = 1


@dataclass
class Analysis:
    """The outcome of :func:`analyze`: the summary, the windows if kept, and the losses."""

    summary: dict
    windows: list[WindowBatch] = field(default_factory=list)
    report: ReadReport | None = None
    frames: int = 0


def is_can_log(path: str | os.PathLike[str]) -> bool:
    """Whether ``path`` is a python-can log format (by suffix, as python-can decides)."""
    return Path(path).suffix.lower() in CAN_LOG_SUFFIXES


def recorded_setup(reader: RecordingReader) -> tuple[Calibration | None, SiteSetup | None]:
    """The calibration and site set-up stored in one of our recordings (None where absent)."""
    meta = reader.metadata
    calibration = Calibration.from_metadata(meta["calibration"]) if "calibration" in meta else None
    site = SiteSetup.from_metadata(meta["site"]) if "site" in meta else None
    return calibration, site


def _can_log_batches(path: str | os.PathLike[str], batch_frames: int) -> Iterator[FrameBatch]:
    try:
        reader = can.LogReader(os.fspath(path))
    except ValueError as exc:
        raise ParameterError(f"{path}: {exc}") from None
    pending: list[can.Message] = []
    with reader:
        for message in reader:
            pending.append(message)
            if len(pending) >= batch_frames:
                yield frames_from_messages(pending)
                pending = []
    if pending:
        yield frames_from_messages(pending)


class WindowCollector:
    """A sink that keeps the windows (for plots); everything else it ignores."""

    def __init__(self) -> None:
        self.windows: list[WindowBatch] = []

    def write_frames(self, frames: FrameBatch, decoded: object) -> None:
        """Frames are not kept."""

    def write_windows(self, windows: WindowBatch) -> None:
        self.windows.append(windows)

    def write_bus_stats(self, t_ns: int, stats: object) -> None:
        """Statistics are in the summary."""

    def write_event(self, t_ns: int, level: str, text: str) -> None:
        """Events are not kept."""

    def write_identification(self, t_ns: int, fit: object) -> None:
        """The final fit is in the summary."""

    def poll(self) -> None:
        """Nothing to flush."""

    def close(self) -> None:
        """Nothing to close."""


def analyze(
    frames: Iterator[FrameBatch],
    calibration: Calibration,
    site: SiteSetup,
    *,
    sinks: Sequence[Sink] = (),
    recording: str | None = None,
    keep_windows: bool = False,
) -> Analysis:
    """Run ``frames`` through the logger pipeline; the summary has the keys of ``lgp30 run --json``.

    ``keep_windows`` keeps every window in :attr:`Analysis.windows` (for plots: 10 rows a second).
    """
    collector = WindowCollector()
    pipeline = Pipeline(calibration, ModelComparison(site), [*sinks, collector] if keep_windows else sinks)
    analysis = Analysis(summary={})
    try:
        for batch in frames:
            analysis.frames += len(batch)
            pipeline.process(batch)
    finally:
        analysis.summary = pipeline.finish(recording)
        analysis.windows = collector.windows
    return analysis


def frames_of(path: str | os.PathLike[str], batch_frames: int = 65536, topics: Sequence[str] | None = None):
    """Frame batches of a recording or a python-can log, and the MCAP reader (None for logs)."""
    if is_can_log(path):
        return _can_log_batches(path, batch_frames), None
    reader = RecordingReader(path)
    return reader.iter_frames(batch_frames, topics), reader
