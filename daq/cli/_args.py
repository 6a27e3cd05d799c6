"""Argparse types for the command line's numbers: finite, in their physical range, with one-line errors;
and the options that several subcommands declare alike.

Every numeric option takes its :class:`model.schema.Bound` (the same object the files' schemas use
where the option overrides a file's key), so ``--load-kn inf`` or ``-b -500`` ends as
``lgp30 model: error: argument --load-kn: 'inf': must be a finite number`` with exit status 2.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable

from model.parameters import tyre
from model.schema import Bound

#: bounds of options that no file has (the others come from the files' schemas)
BITRATE = Bound("bit/s", ge=1_000, le=1_000_000, reason="classic CAN runs 1 kbit/s .. 1 Mbit/s")
DATA_BITRATE = Bound("bit/s", ge=1_000, le=20_000_000, reason="a CAN FD data phase, at most 20 Mbit/s")
TIMEOUT_S = Bound("s", gt=0.0, le=10.0, reason="a reply timeout per serial read")
DEFLECTION_M = Bound("m", gt=0.0, lt=tyre().section_height_m, reason="below the tyre's section height")
WIDTH_M = Bound("m", gt=0.0, le=2 * tyre().width_m, reason="at most twice the nominal section width")
SLIP = Bound("", gt=0.0, le=1.0, reason="slip is a fraction")
PATCHES = Bound("", ge=1, le=16, reason="tyres of one vehicle")
CRITICAL_SINKAGE_M = Bound("m", gt=0.0, le=tyre().diameter_m, reason="within the wheel's diameter")
REPLAY_RATE = Bound("", gt=0.0, le=1000.0, reason="playback speed; --max for no pacing")
LOOPS = Bound("", ge=0, le=1_000_000, reason="0 plays forever")
RECORDING_S = Bound("s", ge=0.0, le=1e7, reason="within a recording (115 days)")


def add_protocol_argument(parser: argparse.ArgumentParser) -> None:
    """``--protocol``: the emulated K3GN's protocol (``run``, ``emulate``, ``campaign``)."""
    parser.add_argument(
        "--protocol", choices=("compoway", "modbus"), default="compoway", help="K3GN protocol"
    )


def add_json_argument(parser: argparse.ArgumentParser) -> None:
    """``--json``: the run's summary as one JSON object (``run``, ``log``, ``analyze``)."""
    parser.add_argument("--json", action="store_true", help="print the summary as one JSON object")


def number(bound: Bound) -> Callable[[str], float]:
    """An argparse ``type``: a finite float inside ``bound``."""
    return _parser(bound, float, "a number")


def integer(bound: Bound) -> Callable[[str], int]:
    """An argparse ``type``: an integer inside ``bound``."""
    return _parser(bound, int, "an integer")


def _parser(bound: Bound, kind: type, what: str) -> Callable[[str], float | int]:
    def parse(text: str) -> float | int:
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r}: not {what}") from None
        reason = bound.refusal(value)
        if reason is not None:
            raise argparse.ArgumentTypeError(f"{text!r}: {reason}")
        return value

    parse.__name__ = what  # argparse names the type in its own messages
    return parse
