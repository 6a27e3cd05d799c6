"""``lgp30 run``: the emulated rig and the logger together on the embedded virtual bus."""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import sys
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager

import can

from bridge.bus import open_bus
from bridge.handover import HandOverBus
from bridge.publisher import Publisher
from bridge.rig import Rig, TruthWindows
from daq.cli._args import add_json_argument, add_protocol_argument, number
from daq.cli._setup import (
    RunSetup,
    add_pace_arguments,
    add_scenario_arguments,
)
from daq.cli._sinks import add_record_arguments, open_pipeline, print_outcome
from daq.dashboard import add_rerun_arguments
from daq.live import log_bus, stop_on_signals
from daq.pipeline import Pipeline, Sink
from daq.status import status_wanted
from daq.summary import path_progress
from model.scenario import DURATION_S, PLANTS, Scenario

NAME = "run"
HELP = "run the emulated rig and the logger together on the embedded virtual bus (the main job)"
WRITES_FILES = True

#: simulated time zero of fast runs: 2009-01-01T00:00:00Z, fixed so that runs are reproducible
FAST_EPOCH_NS = 1_230_768_000 * 10**9
#: frames handed to the logger at a time in fast mode (the result does not depend on it)
HAND_OVER_FRAMES = 8192


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options of ``lgp30 run``: scenario, pace, plant, bus, limits, recording, Rerun and ``--json``.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The subcommand's parser.
    """
    add_scenario_arguments(parser)
    add_pace_arguments(parser, realtime=False)
    parser.add_argument(
        "--plant",
        choices=PLANTS,
        default=None,
        help="the plant's soil: its own laws (field, default) or the check mode papers-model",
    )
    parser.add_argument(
        "--via-bus",
        action="store_true",
        help="in fast mode too, send the frames over python-can's virtual bus to a receive thread "
        "(as in real time) instead of handing them to the logger directly; the same numbers",
    )
    add_protocol_argument(parser)
    parser.add_argument(
        "--max-duration",
        "--duration",
        dest="max_duration",
        type=number(DURATION_S),
        default=None,
        metavar="S",
        help="stop after S simulated seconds (default: the scenario's time limit, raised to fit --distance)",
    )
    add_record_arguments(parser)
    add_rerun_arguments(parser)
    add_json_argument(parser)


#: Speed [fraction of the target] a --distance run is given time for when it raises the time limit:
#: the driver starts from rest and slip takes its share, so a run averages well below the target.
PLANNED_SPEED_FRACTION = 0.5


def _time_limited(setup: RunSetup, args: argparse.Namespace) -> RunSetup:
    """The set-up with the time limit of ``--max-duration``, or one raised to let ``--distance`` be
    covered at :data:`PLANNED_SPEED_FRACTION` of the target speed (said on stderr)."""
    scenario = setup.scenario
    if args.max_duration is not None:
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
    """Why a run ended.

    Parameters
    ----------
    position_m : float
        Where the vehicle stopped on the path [m].
    t_ns : int
        Simulated time at the end [ns].
    scenario : model.scenario.Scenario
        The scenario run (its distance and time limit).
    signalled : bool
        Whether SIGINT/SIGTERM (or a campaign's stop) ended it.
    by_option : bool
        Whether the time limit is ``--max-duration``'s.

    Returns
    -------
    str
        ``path covered``, ``time limit`` (the scenario's), ``--max-duration``, ``signal``
        (SIGINT/SIGTERM), or ``stopped`` otherwise.
    """
    if position_m >= scenario.distance_m:
        return "path covered"
    if t_ns >= scenario.max_duration_ns:
        return "--max-duration" if by_option else "time limit"
    return "signal" if signalled else "stopped"


def run(args: argparse.Namespace) -> int:
    """Run ``lgp30 run``: one run of the whole chain (:func:`run_chain`), its summary printed.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line.

    Returns
    -------
    int
        The exit status, 0.
    """
    summary, sinks = run_chain(args)
    print_outcome(summary, sinks, args.json)
    return 0


def run_chain(args: argparse.Namespace, stop: threading.Event | None = None) -> tuple[dict, list[Sink]]:
    """One run of the whole chain as ``args`` (this module's options) ask.

    ``lgp30 campaign`` runs each (scenario, seed) through this same function. In fast mode the
    rig hands its frames to the logger directly (:mod:`bridge.handover`); in real time, or with
    ``--via-bus``, they travel over python-can's virtual bus to a receive thread.

    Parameters
    ----------
    args : argparse.Namespace
        The options of this module.
    stop : threading.Event, optional
        Ends the run early when set; without it SIGINT/SIGTERM do (in the main thread).

    Returns
    -------
    summary : dict
        The run's summary, with ``stop_reason``, ``path_progress`` and the emulator's ``truth``.
    sinks : list of Sink
        The logger's sinks (whose recorder may have stopped on a full disk: :func:`print_outcome`).
    """
    setup = _time_limited(RunSetup.from_args(args), args)
    calibration = setup.calibration
    channel = f"lgp30-run-{os.getpid()}-{time.monotonic_ns()}"
    epoch_ns = time.time_ns() // 10**9 * 10**9 if args.realtime else FAST_EPOCH_NS
    direct = not (args.realtime or args.via_bus)
    if direct:
        sender, receiver_bus = HandOverBus(channel), None
    else:
        sender, receiver_bus = open_bus("virtual", channel), open_bus("virtual", channel)
    buses = [b for b in (sender, receiver_bus) if b is not None]
    truth = TruthWindows(calibration.period_ns, epoch_ns)
    try:  # the rig checks the scenario's faults before a recording is opened
        publisher = Publisher(sender, realtime=args.realtime, epoch_ns=epoch_ns)
        rig = Rig(setup.scenario, publisher, protocol=args.protocol, on_truth=truth.add)
        pipeline = open_pipeline(args, setup, channel="virtual", live=False, status=status_wanted(args.json))
    except BaseException:
        for bus in buses:
            bus.shutdown()
        raise
    signals = stop_on_signals if stop is None else _no_signals
    stop = threading.Event() if stop is None else stop
    try:
        with signals(stop):
            if direct:
                _hand_over(rig, sender, pipeline, stop)
            else:
                _over_bus(rig, publisher, receiver_bus, pipeline, stop)
            signalled = stop.is_set()  # only a signal (or a campaign's stop) sets it before the loop ends
    finally:
        try:
            summary = pipeline.finish(setup.recording)
        finally:
            for bus in buses:
                bus.shutdown()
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
    if rig.run.papers_traction is not None:
        summary["truth"]["soil"] = rig.run.papers_traction.truth()
    return summary, pipeline.sinks


def _hand_over(rig: Rig, bus: HandOverBus, pipeline: Pipeline, stop: threading.Event) -> None:
    """Step the rig and hand the logger its frames every :data:`HAND_OVER_FRAMES`, in this thread
    (``stop`` is looked at between batches). A frame that cannot be encoded ends the run with its
    EncodeError, the frames before it handed on."""
    while not rig.done and not stop.is_set():
        rig.step_until_sent(HAND_OVER_FRAMES - len(bus))  # the hand-over bus keeps every frame sent
        if len(bus) >= HAND_OVER_FRAMES:
            _hand_on(bus, pipeline)
    _hand_on(bus, pipeline)


def _hand_on(bus: HandOverBus, pipeline: Pipeline) -> None:
    """The frames kept by ``bus`` to ``pipeline``; then the error of one that could not be encoded."""
    frames = bus.take()
    if len(frames):
        pipeline.process(frames)
    if bus.refused is not None:
        raise bus.refused


def _over_bus(
    rig: Rig, publisher: Publisher, bus: can.BusABC, pipeline: Pipeline, stop: threading.Event
) -> None:
    """The rig in a thread onto the virtual bus, the logger receiving in this one."""
    halt, sent = threading.Event(), {}  # halt: the logger has ended, so must the rig
    failure: list[BaseException] = []

    def emulate() -> None:
        try:
            while not rig.done and not stop.is_set() and not halt.is_set():
                rig.step()
        except BaseException as exc:  # reported by the main thread
            failure.append(exc)
        finally:
            sent["frames"] = publisher.frames_sent

    thread = threading.Thread(target=emulate, name="lgp30-rig", daemon=True)
    try:
        thread.start()
        log_bus(bus, pipeline, stop=stop, expected_frames=lambda: sent.get("frames"))
    finally:
        halt.set()
        if thread.is_alive():
            thread.join()
    if failure:
        raise failure[0]


@contextmanager
def _no_signals(stop: threading.Event) -> Iterator[None]:
    """The caller owns ``stop``: signals are left alone."""
    yield
