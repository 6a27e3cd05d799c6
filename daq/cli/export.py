"""``lgp30 export FILE --mf4 OUT.mf4``: a recording as ASAM MDF 4 for asammdf, CANape, MATLAB and the like.

The file carries the set-up its decoded and derived channels were computed with
(:mod:`daq.mdfio.setup`), so ``lgp30 analyze OUT.mf4`` needs no ``--scenario``: the recording's
Metadata records verbatim where the export used them (a changed or unsealed record stays
``mismatch`` or ``unverified``), the others sealed afresh (a log's set-up from the options, or an
option's override), the DBC that decoded the channels and the scenario file.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from daq import __version__
from daq.analyze import NothingReadableError, analyze, frames_of, setup_records
from daq.calibration import Calibration
from daq.cli._setup import recording_metadata, scenario_toml
from daq.cli._sinks import DBC_FILE
from daq.cli.analyze import add_setup_arguments, setup_of
from daq.comparison import SiteSetup
from daq.mcapio import RecordingReader, integrity
from daq.mdfio.library import asammdf
from daq.mdfio.setup import MdfSetup
from daq.mdfio.writer import MdfSink
from model.errors import ParameterError
from model.scenario import Scenario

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
    asammdf(f"lgp30 export --mf4 {out}")  # before any work: MDF 4 output needs the [mdf] extra
    if out.exists() and not args.force:
        raise ParameterError(f"--mf4 {out}: exists; --force replaces it")
    if out.suffix.lower() != ".mf4":
        raise ParameterError(f"--mf4 {out}: the name must end in .mf4")
    frames, reader = frames_of(path)
    records = setup_records(path, reader)
    calibration, site, _, scenario = setup_of(args, records)
    sink = MdfSink(out, setup=_setup(args, records, calibration, site, scenario))
    try:
        result = analyze(frames, calibration, site, sinks=[sink], recording=str(path))
    finally:
        if reader is not None:
            reader.close()
    if result.frames == 0:
        raise NothingReadableError(f"{path}: no frame could be read")
    mobility = result.summary["mobility"]
    print(
        f"lgp30 export: wrote {out} ({result.frames} frames; mobility measured {mobility['measured']},"
        f" model {mobility['model']})"
    )
    return 0


def _setup(
    args: argparse.Namespace,
    records: RecordingReader | MdfSetup | None,
    calibration: Calibration,
    site: SiteSetup,
    scenario: Scenario | None,
) -> MdfSetup:
    """The set-up the export used (:func:`setup_of`'s), as the ``.mf4`` embeds it."""
    recorded = records.metadata_records if records is not None else {}
    kept = {"lgp30"} | ({"calibration"} if args.calibration is None else set())
    kept |= {"site", "scenario"} if scenario is None else set()
    used = {"lgp30": {"version": __version__}, **recording_metadata(calibration, site, scenario)}
    embedded = {name: recorded[name] for name in kept if name in recorded}
    embedded |= {
        name: integrity.sealed(name, values) for name, values in used.items() if name not in embedded
    }
    attachments = {DBC_FILE.name: ("text/plain", DBC_FILE.read_bytes())}
    if scenario is not None:
        attachments["scenario.toml"] = ("application/toml", scenario_toml(scenario).encode("utf-8"))
    elif records is not None and "scenario.toml" in records.attachments:
        attachments["scenario.toml"] = records.attachments["scenario.toml"]
    return MdfSetup(embedded, attachments)
