"""``lgp30 export FILE --mf4 OUT.mf4``: a recording as ASAM MDF 4 for asammdf, CANape, MATLAB and the like."""

from __future__ import annotations

import argparse
from pathlib import Path

from daq.analyze import NothingReadableError, analyze, frames_of
from daq.cli.analyze import add_setup_arguments, setup_of
from daq.mdfio.writer import MdfSink
from model.errors import ParameterError

NAME = "export"
HELP = "write a recording as ASAM MDF 4 (raw CAN bus logging, decoded signals, derived channels)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options of ``lgp30 export``: FILE, ``--mf4 OUT.mf4``, ``--force`` and the set-up.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The subcommand's parser.
    """
    parser.add_argument("file", type=Path, help="recording: our MCAP, any MCAP with CAN frames, or a CAN log")
    parser.add_argument("--mf4", type=Path, required=True, metavar="OUT.mf4", help="the MDF 4 file to write")
    parser.add_argument("--force", action="store_true", help="replace OUT.mf4 if it exists")
    add_setup_arguments(parser)


def run(args: argparse.Namespace) -> int:
    """Run ``lgp30 export``: the file through the logger pipeline into an MDF 4 file.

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
        For a FILE that is not a file, an OUT.mf4 that exists (without ``--force``) or is
        not named ``.mf4``.
    daq.analyze.NothingReadableError
        If not a single frame could be read.
    """
    path: Path = args.file
    if not path.is_file():
        raise ParameterError(f"{path}: no such file" if not path.exists() else f"{path}: is not a file")
    out: Path = args.mf4
    if out.exists() and not args.force:
        raise ParameterError(f"--mf4 {out}: exists; --force replaces it")
    if out.suffix.lower() != ".mf4":
        raise ParameterError(f"--mf4 {out}: the name must end in .mf4")
    frames, reader = frames_of(path)
    calibration, site, _ = setup_of(args, reader)
    sink = MdfSink(out)
    try:
        result = analyze(frames, calibration, site, sinks=[sink], recording=str(path))
    finally:
        if reader is not None:
            reader.close()
    if result.frames == 0:
        raise NothingReadableError(f"{path}: no frame could be read")
    print(f"lgp30 export: wrote {out} ({result.frames} frames, {result.summary.get('verdict')} run)")
    return 0
