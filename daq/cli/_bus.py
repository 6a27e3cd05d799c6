"""Bus options shared by every subcommand that opens a bus: python-can's own, plus ``--bus-config``.

:func:`can.cli.add_bus_arguments` adds ``-c -i -b --fd --data-bitrate --bus-kwargs`` and
:func:`can.cli.create_bus_from_namespace` opens the bus they name. Some of its options are adapted:
``-i`` takes any name (an unknown one is a BusError listing the known ones, not argparse's list of
choices), ``-b`` and ``--data-bitrate`` are bounded like every number of the command line,
``--bus-kwargs`` takes one ``KEY=VALUE`` and repeats (python-can's takes several, so
``replay --bus-kwargs a=1 FILE`` would swallow FILE), the help says what the defaults are, and
``--timing`` is left out (python-can's prints the parsed timing on stdout, into ``--json`` output).
Nothing but these options configures the bus: python-can's config files and ``CAN_*``
environment variables are ignored unless ``--bus-config FILE`` names a file, whose ``[default]``
section then fills in what the command line leaves out.
"""

from __future__ import annotations

import argparse
from typing import Any

import can
import can.cli
import can.util

from bridge.bus import bus_config, bus_error, load_bus_config
from bridge.dbc import bitrate as dbc_bitrate
from daq.cli._args import BITRATE, DATA_BITRATE, integer


def add_bus_arguments(parser: argparse.ArgumentParser, default_interface: str = "virtual") -> None:
    """Add the bus option group to ``parser``."""
    overrides: dict[str, dict[str, Any]] = {
        "interface": {"choices": None, "help": f"python-can interface (default: {default_interface})"},
        "channel": {"help": "interface channel, e.g. vcan0 (default: lgp30 for virtual)"},
        "bitrate": {
            "type": integer(BITRATE),
            "help": f"bit rate [bit/s] (default: {dbc_bitrate()}, the DBC's)",
        },
        "data_bitrate": {"type": integer(DATA_BITRATE)},
        "bus_kwargs": {
            "action": "append",
            "nargs": None,
            "type": bus_kwarg,
            "metavar": "KEY=VALUE",
            "help": "extra interface option, repeatable (e.g. --bus-kwargs receive_own_messages=True)",
        },
    }
    group = parser.add_argument_group("bus")
    can.cli.add_bus_arguments(_Adapted(group, overrides), group_title="bus")  # type: ignore[arg-type]
    group.add_argument(
        "--bus-config",
        metavar="FILE",
        help="read python-can options from FILE's [default] section (never read otherwise)",
    )
    parser.set_defaults(_default_interface=default_interface)


class _Adapted:
    """What :func:`can.cli.add_bus_arguments` adds its options to: ``group``, each option with the
    keyword arguments of ``overrides[dest]`` in place of python-can's; ``--timing`` is left out."""

    def __init__(self, group: Any, overrides: dict[str, dict[str, Any]]) -> None:
        self._group = group
        self._overrides = overrides

    def add_argument_group(self, title: str) -> _Adapted:
        return self

    def add_argument(self, *flags: str, **kwargs: Any) -> argparse.Action | None:
        if kwargs["dest"] == "timing":
            return None
        return self._group.add_argument(*flags, **{**kwargs, **self._overrides.get(kwargs["dest"], {})})


def bus_kwarg(text: str) -> tuple[str, Any]:
    """An argparse ``type``: ``"KEY=VALUE"`` -> ``(KEY, value)``, cast as python-can casts config values."""
    key, sep, value = text.partition("=")
    if not sep or not key.strip():
        raise argparse.ArgumentTypeError(f"{text!r} is not KEY=VALUE")
    return key.strip(), can.util.cast_from_string(value.strip())


def bus_target(args: argparse.Namespace) -> tuple[str, str | None]:
    """The interface and channel the parsed options name (None: the interface's default channel)."""
    return _target(args, _below_command_line(args))


def bus_from_args(args: argparse.Namespace) -> can.BusABC:
    """Open the bus the parsed options describe (command line over ``--bus-config`` over defaults)."""
    options = _below_command_line(args)
    interface, channel = _target(args, options)
    rest = {key: value for key, value in options.items() if key not in ("interface", "channel")}
    config = bus_config(interface, channel, **rest)
    try:
        return can.cli.create_bus_from_namespace(args, **config)
    except argparse.ArgumentError as exc:  # python-can's wrapping of whatever the driver raised
        cause = exc.__cause__ or exc
        raise bus_error(cause, interface, config["channel"]) from cause


def _below_command_line(args: argparse.Namespace) -> dict[str, Any]:
    """The options the command line overrides: the subcommand's interface, the DBC's bit rate, and
    ``--bus-config``'s (its channel as text, as on the command line)."""
    options: dict[str, Any] = {"interface": args._default_interface, "bitrate": dbc_bitrate()}
    if args.bus_config:
        options.update(load_bus_config(args.bus_config))
    if "channel" in options:
        options["channel"] = str(options["channel"])
    return options


def _target(args: argparse.Namespace, options: dict[str, Any]) -> tuple[str, str | None]:
    """Interface and channel as :func:`can.cli.create_bus_from_namespace` merges them:
    ``--bus-kwargs`` over ``-i``/``-c`` (absent when not given) over ``options``."""
    given = {key: getattr(args, key) for key in ("interface", "channel") if key in args}
    chosen = {**options, **given, **dict(getattr(args, "bus_kwargs", []))}
    channel = chosen.get("channel")
    return str(chosen["interface"]), None if channel is None else str(channel)
