"""``lgp30 emulate``: the emulated rig alone onto a bus (e.g. SocketCAN vcan0 for HIL rehearsal).

With ``--k3gn-pty`` the rig's K3GN meter is served on a pseudo-terminal with the real protocol bytes
(its device path is the first line of stdout) and the rig sends neither K3GNDisplay nor
K3GNGatewayStats: ``lgp30 gateway --port DEV`` polls the meter and publishes them from its own process.
"""

from __future__ import annotations

import argparse
import sys
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager

from bridge.publisher import Publisher
from bridge.rig import Rig
from daq.cli._args import add_protocol_argument, number
from daq.cli._bus import add_bus_arguments, bus_from_args
from daq.cli._setup import add_pace_arguments, add_scenario_arguments, scenario_from_args
from daq.live import stop_on_signals
from daq.status import StatusLine, status_wanted
from model.errors import ParameterError
from model.plant import Truth
from model.scenario import DURATION_S
from sensors.k3gn import load_config
from sensors.k3gn.server import PtyPort, SerialServer

NAME = "emulate"
HELP = "run the emulated rig alone onto a bus (real time by default)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options of ``lgp30 emulate``: bus, scenario, pace, ``--duration``, K3GN protocol and pty.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The subcommand's parser.
    """
    add_bus_arguments(parser)
    add_scenario_arguments(parser)
    add_pace_arguments(parser, realtime=True)
    parser.add_argument(
        "--duration", type=number(DURATION_S), metavar="S", help="stop after S simulated seconds"
    )
    add_protocol_argument(parser)
    parser.add_argument(
        "--k3gn-pty",
        action="store_true",
        help="serve the K3GN on a pty (path on stdout's first line) for `lgp30 gateway`; no gateway here",
    )


@contextmanager
def serve_k3gn_on_pty(rig: Rig, protocol: str) -> Iterator[str]:
    """Serve ``rig``'s K3GN on a new pty from a thread while inside; yields the device path.

    Build the rig with ``serve_gateway=False`` so that it leaves the gateway's messages to the
    gateway process.

    Parameters
    ----------
    rig : bridge.rig.Rig
        The rig whose K3GN server answers.
    protocol : str
        The K3GN protocol, ``compoway`` or ``modbus`` (it sets the serial framing).

    Yields
    ------
    str
        The pty's device path; the server stops when the block is left.
    """
    comms = load_config().comms
    port = PtyPort()
    server = SerialServer(
        port,
        rig.k3gn_server,
        baud=comms.baud,
        bits_per_character=comms.framing(protocol).bits_per_character,
        send_wait_s=comms.send_wait_s,
    )
    done = threading.Event()
    thread = threading.Thread(
        target=server.serve_forever, args=(done.is_set,), name="lgp30-k3gn-pty", daemon=True
    )
    thread.start()
    try:
        yield port.device_path
    finally:
        done.set()
        thread.join()
        port.close()


def run(args: argparse.Namespace) -> int:
    """Run ``lgp30 emulate``: the rig steps until the scenario ends, ``--duration`` or a signal.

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
        For a ``--duration`` not > 0.
    """
    if args.duration is not None and not args.duration > 0:
        raise ParameterError(f"--duration must be > 0 s, got {args.duration}")
    scenario = scenario_from_args(args)
    bus = bus_from_args(args)
    stop = threading.Event()
    epoch_ns = time.time_ns() // 10**9 * 10**9
    try:
        publisher = Publisher(bus, realtime=args.realtime, epoch_ns=epoch_ns)
        rig = Rig(scenario, publisher, protocol=args.protocol, serve_gateway=not args.k3gn_pty)
        limit_ns = None if args.duration is None else round(args.duration * 1e9)
        started = time.monotonic()
        line = StatusLine() if status_wanted(False) and not args.k3gn_pty else None
        with stop_on_signals(stop), _k3gn_pty(rig, args.protocol, args.k3gn_pty):
            while not rig.done and not stop.is_set() and (limit_ns is None or rig.t_ns < limit_ns):
                truth = rig.step()
                if line is not None:
                    line.update(lambda truth=truth: _status(truth, publisher))
        if line is not None:
            line.close()
    finally:
        bus.shutdown()
    print(
        f"lgp30 emulate: {publisher.frames_sent} frames sent, {publisher.send_errors} refused, "
        f"{rig.t_ns / 1e9:.3f} s simulated, {rig.run.position_m:.1f} m in {time.monotonic() - started:.2f} s"
        f"{', max lateness %.3f ms' % (publisher.max_late_ns / 1e6) if args.realtime else ''}",
        file=sys.stderr,
    )
    return 0


def _status(truth: Truth, publisher: Publisher) -> str:
    """The rig's status line: simulated time, the plant's position, speed, slip and tractive force
    (the emulator's truth: there is no logger here), frames sent and refused."""
    return (
        f"{truth.t_ns / 1e9:.1f} s | {truth.position_m:.1f} m | {truth.speed_true_mps * 3.6:.1f} km/h | "
        f"slip {truth.slip * 100:.1f} % | F {truth.tractive_force_n / 1e3:.2f} kN | "
        f"{publisher.frames_sent} frames sent | {publisher.send_errors} refused"
    )


@contextmanager
def _k3gn_pty(rig: Rig, protocol: str, wanted: bool) -> Iterator[None]:
    if not wanted:
        yield
        return
    with serve_k3gn_on_pty(rig, protocol) as path:
        print(path, flush=True)
        yield
