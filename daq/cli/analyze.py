"""``lgp30 analyze FILE``: a recording through the logger pipeline offline, as fast as the machine allows."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from daq.analyze import NothingReadableError, analyze, frames_of, recorded_setup, setup_checks, setup_records
from daq.calibration import Calibration
from daq.cli._args import add_json_argument, integer, number
from daq.cli._setup import calibration_for, recording_metadata, scenario_from_args, site_of
from daq.cli._sinks import open_sinks, print_outcome
from daq.comparison import SiteSetup
from daq.curves import CURVE_SLIPS, surveyed_curve
from daq.dashboard import add_rerun_arguments
from daq.dashboard.options import split_rerun_words
from daq.identification import fitted_curve
from daq.mcapio import RecordingReader
from daq.mdfio.setup import MdfSetup
from daq.outputs import claim
from daq.progress import counted, recorded_frames
from daq.records import WindowBatch
from daq.summary import path_progress
from model.constants import DEFAULT_SCENARIO
from model.errors import ParameterError
from model.parameters import limits
from model.scenario import DISTANCE_M, SEED, Scenario

NAME = "analyze"
HELP = "analyse a recording (MCAP, ASC, BLF, candump .log) offline through the logger pipeline"
WRITES_FILES = True


def add_input_arguments(parser: argparse.ArgumentParser, *, file_nargs: str | None = None) -> None:
    """The recording and, for a file without them, its site set-up and calibration (also ``view``'s).

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The subcommand's parser.
    file_nargs : str, optional
        ``nargs`` of FILE: ``"?"`` lets a FILE given after ``--rerun save PATH`` be taken from there
        (:func:`_file_after_rerun`).
    """
    parser.add_argument(
        "file",
        type=Path,
        nargs=file_nargs,
        help="recording: our MCAP, any MCAP with can_msgs/msg/Frame, or a python-can log",
    )
    add_setup_arguments(parser)
    parser.add_argument(
        "--topic", action="append", default=None, help="raw /can/* topic to read (repeatable)"
    )


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options of ``lgp30 analyze``: the input, ``--record``, ``--plot``, Rerun and ``--json``.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The subcommand's parser.
    """
    add_input_arguments(parser, file_nargs="?")
    parser.add_argument("--record", type=Path, default=None, metavar="OUT.mcap", help="write a derived MCAP")
    parser.add_argument("--plot", type=Path, default=None, metavar="OUT.png", help="write the run's figure")
    add_rerun_arguments(parser)
    add_json_argument(parser)


def add_setup_arguments(parser: argparse.ArgumentParser) -> None:
    """``--scenario --seed --distance --calibration``: the set-up of a file that records none.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The subcommand's parser.
    """
    parser.add_argument("--scenario", default=None, help="site set-up when the file has none (name or TOML)")
    parser.add_argument("--seed", type=integer(SEED), help="survey seed with --scenario")
    parser.add_argument(
        "--distance", type=number(DISTANCE_M), metavar="M", help="path length with --scenario"
    )
    parser.add_argument(
        "--calibration", default=None, metavar="FILE", help="calibration TOML instead of the recorded one"
    )


def setup_of(
    args: argparse.Namespace, records: RecordingReader | MdfSetup | None
) -> tuple[Calibration, SiteSetup, dict | None, Scenario | None]:
    """The set-up to analyse a file under, and the checks of the recorded one.

    The options replace the recorded set-up; where the file records none they name it, and a note on
    stderr says when the default scenario is guessed. Each recorded record that is changed,
    unverified or implausible gets one line on stderr.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line (``--scenario --seed --distance --calibration``).
    records : RecordingReader or MdfSetup or None
        Where the recorded set-up is (:func:`daq.analyze.setup_records`; None for a CAN log).

    Returns
    -------
    calibration : Calibration
        The recorded calibration, or the one the options name.
    site : SiteSetup
        The recorded site set-up, or the one the options name.
    checks : dict or None
        :func:`daq.analyze.setup_checks` of the recorded ones (None: a log without set-up records).
    scenario : Scenario or None
        The scenario the options name when the site is theirs (else None).
    """
    calibration, site = recorded_setup(records) if records is not None else (None, None)
    checks = None if records is None else setup_checks(records, calibration, site)
    if checks is not None:
        _warn_setup(args, checks)
    scenario = None
    if args.scenario is not None or site is None:
        if args.scenario is None:
            print(
                f"lgp30 {args.command}: {args.file} has no site set-up; using scenario {DEFAULT_SCENARIO}",
                file=sys.stderr,
            )
        scenario = scenario_from_args(args)
        site = site_of(scenario)
    if args.calibration is not None or calibration is None:
        calibration = calibration_for(site, args.calibration)
    return calibration, site, checks, scenario


def _warn_setup(args: argparse.Namespace, checks: dict) -> None:
    """One line on stderr per recorded set-up record that is changed, unverified, or implausible."""
    where = f"lgp30 {args.command}: {args.file}"
    for name in ("calibration", "site"):
        if checks[name] == "mismatch":
            print(
                f"{where}: the {name} metadata does not match its checksum "
                "(changed after recording): its values are not to be trusted",
                file=sys.stderr,
            )
        elif checks[name] == "unverified":
            print(f"{where}: the {name} metadata has no checksum (unverified)", file=sys.stderr)
    for problem in checks["problems"]:
        print(f"{where}: {problem}", file=sys.stderr)


def _fitted(identified: dict) -> tuple[np.ndarray, np.ndarray] | None:
    """The best-fit traction-slip curve of the summary's ``identified``, or None when nothing was."""
    return (CURVE_SLIPS, fitted_curve(CURVE_SLIPS, identified)) if identified["parameters"] else None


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
    """Run ``lgp30 analyze``: the file through the logger pipeline, its summary printed.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line.

    Returns
    -------
    int
        The exit status, 0.

    Raises
    ------
    model.errors.ParameterError
        For a FILE that is missing or a directory.
    daq.analyze.NothingReadableError
        If not a single frame could be read.
    """
    path = args.file = _file_after_rerun(args)
    if not path.exists():
        raise ParameterError(f"{path}: no such file")
    if path.is_dir():
        raise ParameterError(f"{path}: is a directory, not a recording")
    for output in (args.record, args.plot):  # claimed before the work (open_sinks claims again)
        if output is not None:
            claim(output, force=args.force, inputs=[path])
    frames, reader = frames_of(path, topics=args.topic)
    records = setup_records(path, reader)
    calibration, site, checks, _ = setup_of(args, records)
    scenario = records.metadata.get("scenario", {}).get("name") if records is not None else None
    metadata = recording_metadata(calibration, site, None)
    sinks = open_sinks(
        args, args.record, metadata, None, channel="analyze", live=False, inputs=[path], site=site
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
        if report.chunks_out_of_order or report.frames_out_of_order:
            print(
                f"lgp30 analyze: {path} has {report.chunks_out_of_order} chunks out of time order: "
                f"analysed in time order ({report.frames_out_of_order} frames still out of order dropped)",
                file=sys.stderr,
            )
        result.summary["damage"] = {
            "complete": report.complete,
            "chunks_read": report.chunks_read,
            "chunks_damaged": report.chunks_damaged,
            "bytes_unreadable": report.bytes_unreadable,
            "chunks_out_of_order": report.chunks_out_of_order,
            "frames_out_of_order": report.frames_out_of_order,
        }
        reader.close()
    if checks is not None:
        result.summary.setdefault("damage", {}).update(
            metadata={name: checks[name] for name in ("calibration", "site")},
            setup_problems=checks["problems"],
        )
    if result.frames == 0:
        raise NothingReadableError(f"{path}: no frame could be read")
    if args.plot is not None and result.windows:
        from daq.plots import plot_run

        written = plot_run(
            WindowBatch.concat(result.windows),
            args.plot,
            model_curve=surveyed_curve(site),
            fitted_curve=_fitted(result.summary["identified"]),
            limits=limits(),
            title=f"{scenario} ({path.name})" if scenario else path.name,
            verdicts={k: result.summary["mobility"][k] for k in ("measured", "model")},
            force=args.force,
        )
        print(f"lgp30 analyze: figure written to {written}", file=sys.stderr)
    print_outcome(result.summary, sinks, args.json)
    return 0
