"""``lgp30 gateway``: the K3GN serial gateway in its own process, from a serial port onto the bus.

Polls the K3GN on ``--port`` (a serial device, or the pty of ``lgp30 emulate --k3gn-pty`` or
``lgp30 k3gn``) at the DBC cycle of K3GNDisplay and publishes K3GNDisplay and,
at its own cycle, K3GNGatewayStats. Timeouts and protocol errors are counted by the gateway; a port
that vanishes is reopened on the next poll (``Reconnects``). A cycle that starts after the next one
was due is skipped and counted. Ends on SIGINT/SIGTERM or after ``--duration`` with a summary on
stderr.
"""

from __future__ import annotations

import argparse
import math
import sys
import threading
import time
from typing import Any

import serial

from bridge.dbc import cycle_time_ns, message_by_name
from bridge.k3gn_gateway import K3GNGateway
from bridge.publisher import Publisher, Schedule
from daq.cli._args import TIMEOUT_S, integer, number
from daq.cli._bus import add_bus_arguments, bus_from_args
from daq.live import stop_on_signals
from model.errors import ParameterError
from model.scenario import DURATION_S
from sensors.k3gn import load_config
from sensors.k3gn.config import BAUD, PROTOCOLS, UNIT, SerialSettings

NAME = "gateway"
HELP = "poll a K3GN over a serial port and publish K3GNDisplay and K3GNGatewayStats onto a bus"

DISPLAY, STATS = "K3GNDisplay", "K3GNGatewayStats"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options of ``lgp30 gateway``: the serial port, protocol, unit, baud, timeouts and bus.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The subcommand's parser.
    """
    parser.add_argument("--port", required=True, metavar="DEV", help="serial device, e.g. /dev/ttyUSB0")
    parser.add_argument("--protocol", choices=PROTOCOLS, help="protocol (default: k3gn.toml comms.protocol)")
    parser.add_argument("--unit", type=integer(UNIT), help="unit number (default: comms.unit)")
    parser.add_argument("--baud", type=integer(BAUD), help="bit rate [bit/s] (default: comms.baud)")
    parser.add_argument(
        "--timeout",
        type=number(TIMEOUT_S),
        default=0.05,
        metavar="S",
        help="reply timeout per read [s] (default 0.05)",
    )
    parser.add_argument("--duration", type=number(DURATION_S), metavar="S", help="stop after S seconds")
    add_bus_arguments(parser)


def open_port(device: str, baud: int, framing: SerialSettings, timeout_s: float) -> serial.Serial:
    """The serial port ``device`` with the protocol's framing.

    Parameters
    ----------
    device : str
        The serial device (``/dev/ttyUSB0``, a pty).
    baud : int
        Bit rate [bit/s].
    framing : sensors.k3gn.config.SerialSettings
        Data bits, parity and stop bits of the protocol.
    timeout_s : float
        Reply timeout per read [s].

    Returns
    -------
    serial.Serial
        The open port.

    Raises
    ------
    serial.SerialException, OSError
        If the port cannot be opened.
    """
    return serial.Serial(
        device,
        baudrate=baud,
        bytesize=framing.data_bits,
        parity=framing.parity,
        stopbits=framing.stop_bits,
        timeout=timeout_s,
    )


def gateway_schedule() -> Schedule:
    """K3GNDisplay and K3GNGatewayStats at their DBC cycles, ticking at the shorter one's divisor.

    Returns
    -------
    bridge.publisher.Schedule
        The schedule, its step the greatest common divisor of the two cycles [ns].
    """
    cycles = {name: cycle_time_ns(message_by_name(name)) for name in (DISPLAY, STATS)}
    return Schedule(cycles, math.gcd(*cycles.values()))


def run(args: argparse.Namespace) -> int:
    """Run ``lgp30 gateway``: poll and publish until SIGINT/SIGTERM or ``--duration``.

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
        For a ``--baud``, ``--timeout`` or ``--duration`` not > 0, or a port that cannot be opened.
    """
    config = load_config()
    protocol = args.protocol or config.comms.protocol
    unit = config.comms.unit if args.unit is None else args.unit
    baud = config.comms.baud if args.baud is None else args.baud
    if baud <= 0:
        raise ParameterError(f"--baud = {baud} (expected > 0)")
    if not args.timeout > 0:
        raise ParameterError(f"--timeout = {args.timeout} (expected > 0 s)")
    if args.duration is not None and not args.duration > 0:
        raise ParameterError(f"--duration must be > 0 s, got {args.duration}")
    framing = config.comms.framing(protocol)

    def reopen() -> Any:
        return open_port(args.port, baud, framing, args.timeout)

    try:
        port = reopen()
    except (serial.SerialException, OSError) as exc:
        raise ParameterError(f"--port {args.port!r}: cannot open: {' '.join(str(exc).split())}") from None
    gateway = K3GNGateway(port, protocol, unit, args.timeout, port_factory=reopen, config=config)
    schedule = gateway_schedule()
    bus = bus_from_args(args)
    stop = threading.Event()
    skipped = 0
    try:
        publisher = Publisher(bus, realtime=False)
        start_ns = time.monotonic_ns()
        limit_ns = None if args.duration is None else round(args.duration * 1e9)
        t_ns = 0
        with stop_on_signals(stop):
            while not stop.wait(max(0.0, (start_ns + t_ns - time.monotonic_ns()) / 1e9)):
                if limit_ns is not None and t_ns >= limit_ns:
                    break
                for name in schedule.due(t_ns):
                    reading = gateway.poll() if name == DISPLAY else gateway.stats
                    publisher.send_reading(name, reading, t_ns)
                t_ns += schedule.step_ns
                behind = (time.monotonic_ns() - start_ns - t_ns) // schedule.step_ns
                if behind > 0:
                    skipped += behind
                    t_ns += behind * schedule.step_ns
    finally:
        gateway.close()
        bus.shutdown()
    stats = gateway.stats
    print(
        f"lgp30 gateway: {protocol} unit {unit} on {args.port}: {stats.polls} polls, {stats.timeouts} "
        f"timeouts, {stats.protocol_errors} protocol errors, {stats.reconnects} reconnects, "
        f"{publisher.frames_sent} frames sent, {skipped} cycles skipped",
        file=sys.stderr,
    )
    return 0
