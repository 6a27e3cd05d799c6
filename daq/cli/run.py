"""``lgp30 run``: the emulated rig and the logger together on the embedded virtual bus."""

from __future__ import annotations

import argparse
import os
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
from model.scenario import PLANTS

NAME = "run"
HELP = "run the emulated rig and the logger together on the embedded virtual bus (the main job)"

#: simulated time zero of fast runs: 2009-01-01T00:00:00Z, fixed so that runs are reproducible
FAST_EPOCH_NS = 1_230_768_000 * 10**9


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_scenario_arguments(parser)
    add_pace_arguments(parser, realtime=False)
    parser.add_argument(
        "--plant",
        choices=PLANTS,
        default=None,
        help="the plant's soil: its own laws (field, default) or the check mode papers-model",
    )
    parser.add_argument(
        "--protocol", choices=("compoway", "modbus"), default="compoway", help="K3GN protocol"
    )
    add_record_arguments(parser)
    add_rerun_arguments(parser)
    parser.add_argument("--json", action="store_true", help="print the summary as one JSON object")


def run(args: argparse.Namespace) -> int:
    setup = RunSetup.from_args(args)
    calibration = setup.calibration
    channel = f"lgp30-run-{os.getpid()}-{time.monotonic_ns()}"
    epoch_ns = time.time_ns() // 10**9 * 10**9 if args.realtime else FAST_EPOCH_NS
    sender, receiver_bus = open_bus("virtual", channel), open_bus("virtual", channel)
    truth = TruthWindows(calibration.period_ns, epoch_ns, {})
    try:  # the rig checks the scenario's faults before a recording is opened
        publisher = Publisher(sender, realtime=args.realtime, epoch_ns=epoch_ns)
        rig = Rig(setup.scenario, publisher, protocol=args.protocol, on_truth=truth.add)
        pipeline = open_pipeline(args, setup, channel="virtual", live=False)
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
    summary["truth"] = {
        "tractive_force_kn_mean": round(force_n / 1e3, 4),
        "slip_mean": round(slip, 5),
        "frames_sent": publisher.frames_sent,
        "stuck_events": sum(1 for _, kind, _ in rig.run.events if kind == "stuck"),
    }
    if rig.run.papers_traction is not None:
        summary["truth"]["soil"] = rig.run.papers_traction.truth()
    print_summary(summary, args.json)
    return 0
