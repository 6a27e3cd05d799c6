"""``lgp30 log``: the logger alone, for a rig (or an ECU) in another process.

When the bus fails (interface down, adapter gone) the logger reopens it with backoff, prints one
line per outage and per reconnect on stderr, and adds ``bus_reconnects`` and ``bus_gaps`` to the
summary; ``--no-reconnect`` ends it at the first failure instead (exit status 1).
"""

from __future__ import annotations

import argparse
import sys
import threading

import can

from bridge.bus import DEFAULT_VIRTUAL_CHANNEL, bus_error
from daq.cli._args import add_json_argument, number
from daq.cli._bus import add_bus_arguments, bus_from_args, bus_target
from daq.cli._setup import (
    RunSetup,
    add_scenario_arguments,
)
from daq.cli._sinks import add_record_arguments, open_pipeline, print_outcome
from daq.dashboard import add_rerun_arguments
from daq.live import checked_bus, log_bus, reconnect_summary, stop_on_signals
from daq.status import status_wanted
from model.errors import ParameterError
from model.scenario import DURATION_S

NAME = "log"
HELP = "log a bus: decode, convert, compare with the model, record MCAP, drive Rerun"
WRITES_FILES = True


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options of ``lgp30 log``: bus, scenario, recording, Rerun, duration, JSON, reconnects.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The subcommand's parser.
    """
    add_bus_arguments(parser)
    add_scenario_arguments(parser)
    add_record_arguments(parser)
    add_rerun_arguments(parser)
    parser.add_argument("--duration", type=number(DURATION_S), metavar="S", help="stop after S seconds")
    add_json_argument(parser)
    parser.add_argument(
        "--no-reconnect", action="store_true", help="stop at the first bus failure instead of reopening"
    )


def _open(args: argparse.Namespace) -> can.BusABC:
    return checked_bus(bus_from_args(args), *bus_target(args))


def _event(line: str) -> None:
    print(f"lgp30 log: {line}", file=sys.stderr, flush=True)


def run(args: argparse.Namespace) -> int:
    """Run ``lgp30 log``: log the bus until ``--duration``, a signal or (``--no-reconnect``) a bus failure.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line.

    Returns
    -------
    int
        The exit status: 0, or 1 if the bus failed.

    Raises
    ------
    model.errors.ParameterError
        For a ``--duration`` not > 0.
    """
    if args.duration is not None and not args.duration > 0:
        raise ParameterError(f"--duration must be > 0 s, got {args.duration}")
    setup = RunSetup.from_args(args, record_prefix="log-")
    bus = _open(args)
    interface, given_channel = bus_target(args)
    channel = given_channel or (DEFAULT_VIRTUAL_CHANNEL if interface == "virtual" else interface)
    if interface == "virtual":
        _event(
            "warning: python-can's virtual bus is in-process: frames sent by another process "
            "(lgp30 emulate, lgp30 replay) never arrive here. Use SocketCAN (-i socketcan -c vcan0) "
            "for two processes, or lgp30 run for rig and logger in one"
        )
    stop = threading.Event()
    try:
        with stop_on_signals(stop):  # from here a SIGINT/SIGTERM stops cleanly, even during set-up
            pipeline = open_pipeline(args, setup, channel=channel, live=True, status=status_wanted(args.json))
            _event(f"logging {interface} channel {channel!r}")  # ready: the receive loop starts now
            try:
                receiver = log_bus(
                    bus,
                    pipeline,
                    stop=stop,
                    duration_s=args.duration,
                    reopen=None if args.no_reconnect else lambda: _open(args),
                    on_event=_event,
                )
                bus = receiver.bus
            finally:
                summary = pipeline.finish(setup.recording)
    finally:
        bus.shutdown()
    summary.update(reconnect_summary(receiver))
    if receiver.error is not None:
        summary["bus_error"] = str(bus_error(receiver.error, interface, given_channel, "receive on"))
        _event(f"error: {summary['bus_error']}")
    print_outcome(summary, pipeline.sinks, args.json)
    return 1 if receiver.error is not None else 0
