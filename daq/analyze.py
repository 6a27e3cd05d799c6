"""Offline analysis: a recording through the very same pipeline as the live logger, streamed.

Our MCAP recordings carry their calibration and site set-up as metadata, and so does an ``.mf4``
that ``lgp30 export`` wrote (:mod:`daq.mdfio.setup`), so the analysis reproduces the live run's
numbers exactly. Other inputs (an MCAP from another writer, CAN logs: MDF 4, ASC, BLF, candump
.log ...: :mod:`daq.logfiles`) need the set-up from the command line.
"""

from __future__ import annotations

import os
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field

from bridge.frames import FrameBatch
from daq.calibration import Calibration
from daq.comparison import ModelComparison, SiteSetup, tyre_setting
from daq.logfiles import is_can_log, log_batches
from daq.mcapio import ReadReport, RecordingReader
from daq.mdfio import is_mdf
from daq.mdfio.setup import MdfSetup, read_mdf_setup
from daq.pipeline import Pipeline, Sink
from daq.records import WindowBatch
from model.errors import Lgp30Error
from model.reading import PRIMARY

#: largest relative difference between a recorded rolling radius and the tyre model's [-]
ROLLING_RADIUS_TOLERANCE = 0.15


class NothingReadableError(Lgp30Error):
    """Not a single frame could be read from the input (exit status 1: the input, not the usage)."""

    exit_code = 1


@dataclass
class Analysis:
    """The outcome of :func:`analyze`: the summary, the windows if kept, and the losses.

    Parameters
    ----------
    summary : dict
        The run summary, with the keys of ``lgp30 run --json``.
    windows : list of WindowBatch
        Every window, if kept (``keep_windows``); empty otherwise.
    report : ReadReport or None
        What reading the recording lost (None for CAN logs).
    frames : int
        Frames analysed.
    """

    summary: dict
    windows: list[WindowBatch] = field(default_factory=list)
    report: ReadReport | None = None
    frames: int = 0


def setup_records(
    path: str | os.PathLike[str], reader: RecordingReader | None
) -> RecordingReader | MdfSetup | None:
    """Where the input's recorded set-up is.

    Parameters
    ----------
    path : str or os.PathLike
        The input file.
    reader : RecordingReader or None
        Its MCAP reader (None for a CAN log).

    Returns
    -------
    RecordingReader or MdfSetup or None
        ``reader``, the set-up an exported ``.mf4`` embeds, or None (a log that records none).
    """
    if reader is not None:
        return reader
    return read_mdf_setup(path) if is_mdf(path) else None


def recorded_setup(reader: RecordingReader | MdfSetup) -> tuple[Calibration | None, SiteSetup | None]:
    """The calibration and site set-up stored in one of our recordings.

    Parameters
    ----------
    reader : RecordingReader or MdfSetup
        The recording, or the set-up an exported ``.mf4`` embeds.

    Returns
    -------
    calibration : Calibration or None
        The recorded calibration (None if absent).
    site : SiteSetup or None
        The recorded site set-up (None if absent).
    """
    meta = reader.metadata
    calibration = Calibration.from_metadata(meta["calibration"]) if "calibration" in meta else None
    site = SiteSetup.from_metadata(meta["site"]) if "site" in meta else None
    return calibration, site


def setup_checks(
    reader: RecordingReader | MdfSetup, calibration: Calibration | None, site: SiteSetup | None
) -> dict:
    """How far the recorded set-up can be trusted.

    The sanity check: the rolling radius lies within :data:`ROLLING_RADIUS_TOLERANCE` of the tyre
    model's (P2 Eqs 9-11 via :func:`daq.comparison.tyre_setting`, primary reading) at the recorded
    load and inflation;
    the calibration's own bounds are checked when it is built (:class:`daq.calibration.Calibration`).

    Parameters
    ----------
    reader : RecordingReader or MdfSetup
        The recording, or the set-up an exported ``.mf4`` embeds.
    calibration : Calibration or None
        Its recorded calibration (:func:`recorded_setup`).
    site : SiteSetup or None
        Its recorded site set-up.

    Returns
    -------
    dict
        Each Metadata record's checksum status under ``calibration`` and ``site`` (``verified``,
        ``unverified``, ``mismatch``: :attr:`RecordingReader.metadata_status`; ``absent``), and the
        physical sanity problems of the recorded calibration and site (``problems``: one line each).
    """
    checks: dict = {name: reader.metadata_status.get(name, "absent") for name in ("calibration", "site")}
    problems = []
    if calibration is not None and site is not None:
        model_m = float(tyre_setting(site, PRIMARY).rolling_radius_m)
        if abs(calibration.rolling_radius_m / model_m - 1.0) > ROLLING_RADIUS_TOLERANCE:
            problems.append(
                f"calibration rolling_radius_m={calibration.rolling_radius_m!r} is more than "
                f"{ROLLING_RADIUS_TOLERANCE:.0%} from the tyre's {model_m:.4f} m at the recorded load"
            )
    checks["problems"] = problems
    return checks


class WindowCollector(Sink):
    """A sink that keeps the windows (for plots); everything else it ignores."""

    def __init__(self) -> None:
        self.windows: list[WindowBatch] = []

    def write_windows(self, windows: WindowBatch) -> None:
        """Keep a batch of windows.

        Parameters
        ----------
        windows : WindowBatch
            The windows, appended to :attr:`windows`.
        """
        self.windows.append(windows)


def analyze(
    frames: Iterator[FrameBatch],
    calibration: Calibration,
    site: SiteSetup,
    *,
    sinks: Sequence[Sink] = (),
    recording: str | None = None,
    keep_windows: bool = False,
) -> Analysis:
    """Run frames through the logger pipeline; the summary has the keys of ``lgp30 run --json``.

    Parameters
    ----------
    frames : iterator of bridge.frames.FrameBatch
        The frame batches, in time order.
    calibration : Calibration
        Calibration of the instruments.
    site : SiteSetup
        Site set-up the model is compared under.
    sinks : sequence of Sink, optional
        Further sinks of the pipeline (e.g. a recorder).
    recording : str, optional
        The recording the summary names (its ``recording`` key).
    keep_windows : bool, default False
        Keep every window in :attr:`Analysis.windows` (for plots: 10 rows a second).

    Returns
    -------
    Analysis
        The summary, the frame count, and the windows if kept.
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
    """Frame batches of a recording or a CAN log, and the MCAP reader.

    Parameters
    ----------
    path : path-like
        An MCAP recording or a CAN log (:func:`daq.logfiles.is_can_log`).
    batch_frames : int, default 65536
        Frames per batch.
    topics : sequence of str, optional
        An MCAP's ``/can/*`` topics, or an MDF file's bus channels, to read (default: all).

    Returns
    -------
    batches : iterator of bridge.frames.FrameBatch
        The frame batches.
    reader : RecordingReader or None
        The MCAP reader (None for logs).
    """
    if is_can_log(path):
        return log_batches(path, batch_frames, topics), None
    reader = RecordingReader(path)
    return reader.iter_frames(batch_frames, topics), reader
