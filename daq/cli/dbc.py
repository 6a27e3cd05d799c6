"""``lgp30 dbc``: the bus contract, as the DBC file or as a message catalogue with the bus load."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from cantools.database.can import Database, Message, Signal

from bridge.busload import BusLoad, bus_load
from bridge.dbc import cycle_time_ns, dbc_text, load_database
from daq.outputs import claim, write_atomic

NAME = "dbc"
HELP = "print the DBC (the bus contract), write it with -o, or show the message catalogue with --table"
WRITES_FILES = True

#: bus-load budget shown next to the figure [fraction of the bit rate]
LOAD_BUDGET = 0.5


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options of ``lgp30 dbc``: ``-o FILE`` and ``--table``.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The subcommand's parser.
    """
    parser.add_argument("-o", "--output", metavar="FILE", type=Path, help="write the DBC to FILE")
    parser.add_argument(
        "--table", action="store_true", help="print the message catalogue and the bus load instead"
    )


def run(args: argparse.Namespace) -> int:
    """Run ``lgp30 dbc``: the DBC text, or with ``--table`` the catalogue, to stdout or ``-o FILE``.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line.

    Returns
    -------
    int
        The exit status, 0.
    """
    text = catalogue(load_database()) if args.table else dbc_text()
    if args.output is None:
        sys.stdout.write(text)
    else:
        write_atomic(claim(args.output, force=args.force), text.encode("utf-8"), force=args.force)
    return 0


def catalogue(db: Database) -> str:
    """The message catalogue of a DBC and its worst-case bus load, as text.

    Parameters
    ----------
    db : cantools.database.can.Database
        The DBC.

    Returns
    -------
    str
        One block of lines per message, then the bus load; ends with a newline.
    """
    lines = []
    for message in db.messages:
        lines += _message_lines(message)
        lines.append("")
    lines += _load_lines(bus_load(db))
    return "\n".join(lines) + "\n"


def _message_lines(message: Message) -> list[str]:
    cycle_ms = cycle_time_ns(message) / 1e6
    header = (
        f"0x{message.frame_id:03X} {message.name}  DLC {message.length}  cycle {cycle_ms:g} ms"
        f"  from {', '.join(message.senders)}"
    )
    rows = [("signal", "bits", "unit", "scale", "offset", "min", "max", "comment")]
    rows += [_signal_row(s) for s in message.signals]
    widths = [max(len(row[i]) for row in rows) for i in range(len(rows[0]) - 1)]
    table = [
        "    " + "  ".join(c.ljust(w) for c, w in zip(row, widths, strict=False)) + "  " + row[-1]
        for row in rows
    ]
    return [header, f"  {message.comment or ''}", *(line.rstrip() for line in table)]


def _signal_row(signal: Signal) -> tuple[str, ...]:
    sign = "-" if signal.is_signed else "+"
    return (
        signal.name,
        f"{signal.start}|{signal.length}{sign}",
        signal.unit or "",
        f"{signal.conversion.scale:.12g}",
        f"{signal.conversion.offset:.12g}",
        f"{signal.minimum:.12g}",
        f"{signal.maximum:.12g}",
        " ".join(filter(None, [signal.comment, _choices(signal)])),
    )


def _choices(signal: Signal) -> str:
    """The signal's value table as ``{0=OK, 1=Timeout}``, or "" if it has none."""
    if not signal.choices:
        return ""
    return "{" + ", ".join(f"{raw}={label}" for raw, label in signal.choices.items()) + "}"


def _load_lines(load: BusLoad) -> list[str]:
    lines = [f"Bus load at {load.bitrate / 1000:g} kbit/s (11-bit data frames, worst-case bit stuffing):"]
    for m in load.messages:
        lines.append(
            f"  0x{m.frame_id:03X} {m.name:<18} {m.frames_per_s:8.1f} frames/s x {m.bits_per_frame} bits"
            f" = {m.bits_per_s:9.0f} bit/s  {100 * m.bits_per_s / load.bitrate:6.2f} %"
        )
    lines.append(
        f"  total {load.frames_per_s:.1f} frames/s, {load.bits_per_s:.0f} bit/s:"
        f" {100 * load.fraction:.2f} % of the bus (budget {100 * LOAD_BUDGET:g} %)"
    )
    return lines
