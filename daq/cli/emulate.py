"""``lgp30 emulate``: the emulated rig alone onto a bus (e.g. SocketCAN vcan0 for HIL rehearsal)."""

from __future__ import annotations

import argparse
import sys
import threading
import time

from bridge.publisher import Publisher
from bridge.rig import Rig
from daq.cli._bus import add_bus_arguments, bus_from_args
from daq.cli._setup import add_scenario_arguments, scenario_from_args
from daq.live import stop_on_signals
from model.errors import ParameterError

NAME = "emulate"
HELP = "run the emulated rig alone onto a bus (real time by default)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_bus_arguments(parser)
    add_scenario_arguments(parser)
    pace = parser.add_mutually_exclusive_group()
    pace.add_argument("--realtime", dest="realtime", action="store_true", help="paced in real time (default)")
    pace.add_argument("--fast", dest="realtime", action="store_false", help="as fast as possible")
    parser.set_defaults(realtime=True)
    parser.add_argument(
        "--duration", type=float, default=None, metavar="S", help="stop after S simulated seconds"
    )
    parser.add_argument(
        "--protocol", choices=("compoway", "modbus"), default="compoway", help="K3GN protocol"
    )


def run(args: argparse.Namespace) -> int:
    if args.duration is not None and not args.duration > 0:
        raise ParameterError(f"--duration must be > 0 s, got {args.duration}")
    scenario = scenario_from_args(args)
    bus = bus_from_args(args)
    stop = threading.Event()
    epoch_ns = time.time_ns() // 10**9 * 10**9
    try:
        publisher = Publisher(bus, realtime=args.realtime, epoch_ns=epoch_ns)
        rig = Rig(scenario, publisher, protocol=args.protocol)
        limit_ns = None if args.duration is None else round(args.duration * 1e9)
        started = time.monotonic()
        with stop_on_signals(stop):
            while not rig.done and not stop.is_set() and (limit_ns is None or rig.t_ns < limit_ns):
                rig.step()
    finally:
        bus.shutdown()
    print(
        f"lgp30 emulate: {publisher.frames_sent} frames sent, {publisher.send_errors} refused, "
        f"{rig.t_ns / 1e9:.3f} s simulated, {rig.run.position_m:.1f} m in {time.monotonic() - started:.2f} s"
        f"{', max lateness %.3f ms' % (publisher.max_late_ns / 1e6) if args.realtime else ''}",
        file=sys.stderr,
    )
    return 0
