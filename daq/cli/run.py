"""``lgp30 run``: the emulated rig and the logger together on the embedded virtual bus."""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import sys
import threading
import time

from bridge.bus import open_bus
from bridge.publisher import Publisher
from bridge.rig import Rig, TruthWindows
from daq.cli._setup import (
    RunSetup,
    add_pace_arguments,
    add_scenario_arguments,
    print_summary,
)
from daq.cli._sinks import add_record_arguments, open_pipeline
from daq.dashboard import add_rerun_arguments
from daq.live import log_bus, stop_on_signals
from daq.status import status_wanted
from daq.summary import path_progress
from model.errors import ParameterError
from model.scenario import Scenario

NAME = "run"
HELP = "run the emulated rig and the logger together on the embedded virtual bus (the main job)"

#: simulated time zero of fast runs: 2009-01-01T00:00:00Z, fixed so that runs are reproducible
FAST_EPOCH_NS = 1_230_768_000 * 10**9


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_scenario_arguments(parser)
    add_pace_arguments(parser, realtime=False)
    parser.add_argument(
        "--protocol", choices=("compoway", "modbus"), default="compoway", help="K3GN protocol"
    )
    parser.add_argument(
        "--max-duration",
        "--duration",
        dest="max_duration",
        type=float,
        default=None,
        metavar="S",
        help="stop after S simulated seconds (default: the scenario's time limit, raised to fit --distance)",
    )
    add_record_arguments(parser)
    add_rerun_arguments(parser)
    parser.add_argument("--json", action="store_true", help="print the summary as one JSON object")


#: Speed [fraction of the target] a --distance run is given time for when it raises the time limit:
#: the driver starts from rest and slip takes its share, so a run averages well below the target.
PLANNED_SPEED_FRACTION = 0.5


def _time_limited(setup: RunSetup, args: argparse.Namespace) -> RunSetup:
    """The set-up with the time limit of ``--max-duration``, or one raised to let ``--distance`` be
    covered at :data:`PLANNED_SPEED_FRACTION` of the target speed (said on stderr)."""
    scenario = setup.scenario
    if args.max_duration is not None:
        if not (math.isfinite(args.max_duration) and args.max_duration > 0):
            raise ParameterError(f"--max-duration must be > 0 s, got {args.max_duration}")
        limit_s = args.max_duration
    elif args.distance is not None:
        needed_s = scenario.distance_m / (scenario.target_speed_kmh / 3.6 * PLANNED_SPEED_FRACTION)
        if needed_s <= scenario.max_duration_s:
            return setup
        limit_s = float(math.ceil(round(needed_s, 6)))
        print(
            f"lgp30 run: --distance {scenario.distance_m:g} m at {scenario.target_speed_kmh:g} km/h needs "
            f"more than the scenario's {scenario.max_duration_s:g} s time limit; the limit is now "
            f"{limit_s:g} s (--max-duration S sets it)",
            file=sys.stderr,
        )
    else:
        return setup
    return dataclasses.replace(setup, scenario=dataclasses.replace(scenario, max_duration_s=limit_s))


def stop_reason(position_m: float, t_ns: int, scenario: Scenario, *, signalled: bool, by_option: bool) -> str:
    """Why a run ended: ``path covered``, ``time limit`` (the scenario's), ``--max-duration`` or
    ``signal`` (SIGINT/SIGTERM)."""
    if position_m >= scenario.distance_m:
        return "path covered"
    if t_ns >= scenario.max_duration_ns:
        return "--max-duration" if by_option else "time limit"
    return "signal" if signalled else "stopped"


def run(args: argparse.Namespace) -> int:
    setup = _time_limited(RunSetup.from_args(args), args)
    calibration = setup.calibration
    channel = f"lgp30-run-{os.getpid()}-{time.monotonic_ns()}"
    epoch_ns = time.time_ns() // 10**9 * 10**9 if args.realtime else FAST_EPOCH_NS
    sender, receiver_bus = open_bus("virtual", channel), open_bus("virtual", channel)
    truth = TruthWindows(calibration.period_ns, epoch_ns, {})
    try:  # the rig checks the scenario's faults before a recording is opened
        publisher = Publisher(sender, realtime=args.realtime, epoch_ns=epoch_ns)
        rig = Rig(setup.scenario, publisher, protocol=args.protocol, on_truth=truth.add)
        pipeline = open_pipeline(args, setup, channel="virtual", live=False, status=status_wanted(args.json))
    except BaseException:
        sender.shutdown()
        receiver_bus.shutdown()
        raise
    stop, sent = threading.Event(), {}
    failure: list[BaseException] = []

    def emulate() -> None:
        try:
            while not rig.done and not stop.is_set():
                rig.step()
        except BaseException as exc:  # reported by the main thread
            failure.append(exc)
        finally:
            sent["frames"] = publisher.frames_sent

    thread = threading.Thread(target=emulate, name="lgp30-rig", daemon=True)
    try:
        with stop_on_signals(stop):
            thread.start()
            log_bus(receiver_bus, pipeline, stop=stop, expected_frames=lambda: sent.get("frames"))
            signalled = stop.is_set()  # only a signal sets it before the loop ends
    finally:
        stop.set()
        if thread.is_alive():
            thread.join()
        try:
            summary = pipeline.finish(setup.recording)
        finally:
            sender.shutdown()
            receiver_bus.shutdown()
    if failure:
        raise failure[0]
    force_n = truth.mean_force_n(pipeline.summary.force_windows, calibration.gate_windows)
    slip = truth.mean_slip(pipeline.summary.slip_windows, calibration.gate_windows)
    summary["stop_reason"] = stop_reason(
        rig.run.position_m,
        rig.t_ns,
        setup.scenario,
        signalled=signalled,
        by_option=args.max_duration is not None,
    )
    summary["path_progress"] = path_progress(summary["distance_m"], setup.site.path_length_m)
    summary["truth"] = {
        "path_progress": round(rig.run.position_m / setup.scenario.distance_m, 4),
        "tractive_force_kn_mean": round(force_n / 1e3, 4),
        "slip_mean": round(slip, 5),
        "frames_sent": publisher.frames_sent,
        "stuck_events": sum(1 for _, kind, _ in rig.run.events if kind == "stuck"),
    }
    print_summary(summary, args.json)
    return 0
