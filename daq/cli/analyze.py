"""``lgp30 analyze FILE``: a recording through the logger pipeline offline, as fast as the machine allows."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from daq.analyze import NothingReadableError, analyze, frames_of, recorded_setup
from daq.calibration import Calibration
from daq.cli._setup import calibration_for, print_summary, recording_metadata, scenario_from_args, site_of
from daq.cli._sinks import open_sinks
from daq.comparison import SiteSetup
from daq.curves import surveyed_curve
from daq.dashboard import add_rerun_arguments
from daq.dashboard.options import split_rerun_words
from daq.mcapio import RecordingReader
from daq.progress import counted, recorded_frames
from daq.records import WindowBatch
from daq.summary import path_progress
from model.errors import ParameterError
from model.parameters import limits

NAME = "analyze"
HELP = "analyse a recording (MCAP, ASC, BLF, candump .log) offline through the logger pipeline"


def add_input_arguments(parser: argparse.ArgumentParser, *, file_nargs: str | None = None) -> None:
    """The recording and, for a file without them, its site set-up and calibration (also ``view``'s).

    ``file_nargs="?"`` lets a FILE given after ``--rerun save PATH`` be taken from there
    (:func:`_file_after_rerun`).
    """
    parser.add_argument(
        "file",
        type=Path,
        nargs=file_nargs,
        help="recording: our MCAP, any MCAP with can_msgs/msg/Frame, or a python-can log",
    )
    parser.add_argument("--scenario", default=None, help="site set-up when the file has none (name or TOML)")
    parser.add_argument("--seed", type=int, default=None, help="survey seed with --scenario")
    parser.add_argument(
        "--distance", type=float, default=None, metavar="M", help="path length with --scenario"
    )
    parser.add_argument(
        "--calibration", default=None, metavar="FILE", help="calibration TOML instead of the recorded one"
    )
    parser.add_argument(
        "--topic", action="append", default=None, help="raw /can/* topic to read (repeatable)"
    )


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_input_arguments(parser, file_nargs="?")
    parser.add_argument("--record", type=Path, default=None, metavar="OUT.mcap", help="write a derived MCAP")
    parser.add_argument("--plot", type=Path, default=None, metavar="OUT.png", help="write the run's figure")
    add_rerun_arguments(parser)
    parser.add_argument("--json", action="store_true", help="print the summary as one JSON object")


def _setup(args: argparse.Namespace, reader: RecordingReader | None) -> tuple[Calibration, SiteSetup]:
    calibration, site = recorded_setup(reader) if reader is not None else (None, None)
    if args.scenario is not None or site is None:
        if args.scenario is None:
            print(
                f"lgp30 analyze: {args.file} has no site set-up; using scenario 26kn-15pct-12kmh",
                file=sys.stderr,
            )
        site = site_of(scenario_from_args(args))
    if args.calibration is not None or calibration is None:
        calibration = calibration_for(site, args.calibration)
    return calibration, site


def _file_after_rerun(args: argparse.Namespace) -> Path:
    """FILE, also where argparse gave it to ``--rerun`` (``--rerun save x.rrd FILE``)."""
    words, rest = split_rerun_words(args.rerun)
    if args.file is None and len(rest) == 1:
        args.rerun = words
        return Path(rest[0])
    if args.file is None:
        raise ParameterError("FILE (the recording to analyse) is required")
    return args.file


def run(args: argparse.Namespace) -> int:
    path = args.file = _file_after_rerun(args)
    if not path.exists():
        raise ParameterError(f"{path}: no such file")
    if path.is_dir():
        raise ParameterError(f"{path}: is a directory, not a recording")
    frames, reader = frames_of(path, topics=args.topic)
    calibration, site = _setup(args, reader)
    scenario = reader.metadata.get("scenario", {}).get("name") if reader is not None else None
    sinks = open_sinks(
        args,
        args.record,
        recording_metadata(calibration, site, None),
        None,
        channel="analyze",
        live=False,
        site=site,
    )
    if sys.stderr.isatty():
        total = None if reader is None else recorded_frames(path, args.topic)
        frames = counted(frames, total, path.name)
    result = analyze(
        frames, calibration, site, sinks=sinks, recording=str(path), keep_windows=args.plot is not None
    )
    result.summary["path_progress"] = path_progress(result.summary["distance_m"], site.path_length_m)
    if reader is not None:
        report = reader.report
        if not report.complete:
            last = "none" if report.last_good_t_ns is None else f"{report.last_good_t_ns / 1e9:.3f} s"
            print(
                f"lgp30 analyze: {path} is damaged: {report.reason}; read {report.chunks_read} chunks, "
                f"{report.chunks_damaged} damaged, {report.bytes_unreadable} bytes unreadable, "
                f"last good frame at {last}",
                file=sys.stderr,
            )
        result.summary["damage"] = {
            "complete": report.complete,
            "chunks_read": report.chunks_read,
            "chunks_damaged": report.chunks_damaged,
            "bytes_unreadable": report.bytes_unreadable,
        }
        reader.close()
    if result.frames == 0:
        raise NothingReadableError(f"{path}: no frame could be read")
    if args.plot is not None and result.windows:
        from daq.plots import plot_run

        written = plot_run(
            WindowBatch.concat(result.windows),
            args.plot,
            model_curve=surveyed_curve(site),
            limits=limits(),
            title=f"{scenario} ({path.name})" if scenario else path.name,
            verdicts={k: result.summary["mobility"][k] for k in ("measured", "model")},
        )
        print(f"lgp30 analyze: figure written to {written}", file=sys.stderr)
    print_summary(result.summary, args.json)
    return 0
