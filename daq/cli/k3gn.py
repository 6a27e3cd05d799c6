"""``lgp30 k3gn``: the emulated K3GN panel meter on a pseudo-terminal, for any serial client.

Prints the pty's device path as the first line of stdout, then serves CompoWay/F or Modbus RTU
until SIGINT or SIGTERM and ends with a summary on stderr. The meter's input is the F/V
conditioner's output for a speed of ``--speed-kmh`` (constant) or, without it, the demo signal
of ``k3gn.toml`` ``[demo]``: mean + amplitude x sin(2 pi t / period) [km/h], t from start.
"""

from __future__ import annotations

import argparse
import math
import signal
import sys
import time

from daq.cli._args import integer, number
from model.errors import ParameterError
from sensors.k3gn import FrequencyConditioner, K3GNMeter, K3GNServices, load_config, make_server
from sensors.k3gn.config import BAUD, DEMO_SPEED, PROTOCOLS, UNIT, K3GNConfig
from sensors.k3gn.server import PtyPort, SerialServer

NAME = "k3gn"
HELP = "Serve the emulated K3GN panel meter (CompoWay/F or Modbus RTU) on a pseudo-terminal."
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``lgp30 k3gn`` (defaults from the config file).

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The subcommand's parser.
    """
    parser.add_argument("--protocol", choices=PROTOCOLS, help="protocol (default: comms.protocol)")
    parser.add_argument("--unit", type=integer(UNIT), help="unit number (default: comms.unit)")
    parser.add_argument(
        "--baud", type=integer(BAUD), help="bit rate used for the frame gap (default: comms.baud)"
    )
    parser.add_argument("--config", help="TOML file merged over the shipped sensors/k3gn/k3gn.toml")
    parser.add_argument(
        "--speed-kmh", type=number(DEMO_SPEED), help="constant speed [km/h] (default: the demo signal)"
    )


def speed_signal(config: K3GNConfig, speed_kmh: float | None, t_ns: int) -> float:
    """The speed fed to the conditioner at ``t_ns`` after start [km/h].

    Parameters
    ----------
    config : sensors.k3gn.config.K3GNConfig
        The meter's configuration; its ``[demo]`` gives the demo signal.
    speed_kmh : float or None
        Constant speed [km/h] (None: the demo signal, mean + amplitude x sin(2 pi t / period)).
    t_ns : int
        Time since start [ns].

    Returns
    -------
    float
        The speed [km/h].
    """
    if speed_kmh is not None:
        return speed_kmh
    demo = config.demo
    return demo.mean_speed_kmh + demo.amplitude_kmh * math.sin(2 * math.pi * t_ns * 1e-9 / demo.period_s)


def run(args: argparse.Namespace) -> int:
    """Serve until SIGINT/SIGTERM; exit status 0.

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
        For a unit out of range for the protocol, a ``--baud`` not > 0 or a negative ``--speed-kmh``.
    """
    config = load_config(args.config)
    protocol = args.protocol or config.comms.protocol
    unit = config.comms.unit if args.unit is None else args.unit
    baud = config.comms.baud if args.baud is None else args.baud
    lowest_unit = 1 if protocol == "modbus" else 0
    if not lowest_unit <= unit <= 99:
        raise ParameterError(f"--unit = {unit} (expected {lowest_unit}..99 for {protocol})")
    if baud <= 0:
        raise ParameterError(f"--baud = {baud} (expected > 0)")
    if args.speed_kmh is not None and not args.speed_kmh >= 0:
        raise ParameterError(f"--speed-kmh = {args.speed_kmh} (expected >= 0)")

    meter = K3GNMeter(config)
    conditioner = FrequencyConditioner(config.conditioner)
    server = make_server(K3GNServices(meter), protocol, unit)
    start_ns = time.monotonic_ns()

    def tick(now_ns: int) -> None:
        t_ns = now_ns - start_ns
        speed_mps = speed_signal(config, args.speed_kmh, t_ns) / 3.6
        conditioner.update(t_ns, max(speed_mps, 0.0) * config.demo.pulses_per_m)
        meter.update(t_ns, conditioner.output)

    stopping: list[int] = []
    previous = {
        sig: signal.signal(sig, lambda signum, _frame: stopping.append(signum)) for sig in STOP_SIGNALS
    }
    port = PtyPort()
    try:
        print(port.device_path, flush=True)
        serial_server = SerialServer(
            port,
            server,
            baud=baud,
            bits_per_character=config.comms.framing(protocol).bits_per_character,
            send_wait_s=config.comms.send_wait_s,
            on_tick=tick,
        )
        serial_server.serve_forever(lambda: bool(stopping))
    finally:
        port.close()
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    rejected = sum(server.rejected.values())
    reasons = ", ".join(f"{reason} {n}" for reason, n in sorted(server.rejected.items()))
    print(
        f"lgp30 k3gn: {protocol} unit {unit}: served {server.served} requests, rejected {rejected}"
        + (f" ({reasons})" if reasons else ""),
        file=sys.stderr,
    )
    return 0
