"""Bus options shared by every subcommand that opens a bus: ``-i -c -b --bus-kwargs --bus-config``.

Nothing but these options configures the bus: python-can's config files and ``CAN_*``
environment variables are ignored unless ``--bus-config FILE`` names a file, whose ``[default]``
section then fills in what the command line leaves out.
"""

from __future__ import annotations

import argparse
from typing import Any

import can
import can.util

from bridge.bus import load_bus_config, open_bus
from bridge.dbc import bitrate as dbc_bitrate
from daq.cli._args import BITRATE, integer
from model.errors import ParameterError


def add_bus_arguments(parser: argparse.ArgumentParser, default_interface: str = "virtual") -> None:
    """Add the bus option group to ``parser``."""
    group = parser.add_argument_group("bus")
    group.add_argument(
        "-i",
        "--interface",
        help=f"python-can interface (default: {default_interface})",
    )
    group.add_argument("-c", "--channel", help="interface channel, e.g. vcan0 (default: lgp30 for virtual)")
    group.add_argument(
        "-b",
        "--bitrate",
        type=integer(BITRATE),
        help=f"bit rate [bit/s] (default: {dbc_bitrate()}, the DBC's)",
    )
    group.add_argument(
        "--bus-kwargs",
        metavar="KEY=VALUE",
        action="append",
        default=[],
        help="extra interface option, repeatable (e.g. --bus-kwargs receive_own_messages=True)",
    )
    group.add_argument(
        "--bus-config",
        metavar="FILE",
        help="read python-can options from FILE's [default] section (never read otherwise)",
    )
    parser.set_defaults(_default_interface=default_interface)


def parse_bus_kwargs(items: list[str]) -> dict[str, Any]:
    """``["KEY=VALUE", ...]`` -> options, values cast as python-can casts config values."""
    options: dict[str, Any] = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise ParameterError(f"--bus-kwargs {item!r} is not KEY=VALUE")
        options[key.strip()] = can.util.cast_from_string(value.strip())
    return options


def bus_from_args(args: argparse.Namespace) -> can.BusABC:
    """Open the bus the parsed options describe (command line over ``--bus-config`` over defaults)."""
    options = load_bus_config(args.bus_config) if args.bus_config else {}
    options.update(parse_bus_kwargs(args.bus_kwargs))
    for key in ("interface", "channel", "bitrate"):
        if getattr(args, key) is not None:
            options[key] = getattr(args, key)
    interface = options.pop("interface", args._default_interface)
    channel = options.pop("channel", None)
    bitrate = options.pop("bitrate", dbc_bitrate())
    return open_bus(str(interface), None if channel is None else str(channel), int(bitrate), **options)
