"""``lgp30 replay``: put the raw frames of a recording back onto a bus with the recorded timing."""

from __future__ import annotations

import argparse
import json
import sys
import threading
from collections.abc import Callable
from contextlib import ExitStack
from typing import Any

from tqdm import tqdm

from daq.cli._args import LOOPS, RECORDING_S, REPLAY_RATE, integer, number
from daq.cli._bus import add_bus_arguments, bus_from_args
from daq.live import stop_on_signals
from daq.progress import recorded_frames
from daq.replay import check_options, open_frames, parse_id_filter, replay
from daq.replay.stats import ReplayStats
from model.errors import Lgp30Error, ParameterError

NAME = "replay"
HELP = "replay the CAN frames of a recording (MCAP, or a python-can log: ASC, BLF, candump .log ...)"


class NothingSentError(Lgp30Error):
    """A replay that sent no frame: empty, unreadable or wholly filtered out."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options of ``lgp30 replay``: FILE, timing, selection of the frames and the bus.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The subcommand's parser.
    """
    parser.add_argument("file", metavar="FILE", help="MCAP recording or python-can log (by suffix)")
    timing = parser.add_argument_group("timing")
    pace = timing.add_mutually_exclusive_group()
    pace.add_argument(
        "--rate",
        type=number(REPLAY_RATE),
        default=1.0,
        metavar="R",
        help="playback speed, e.g. 0.5, 2, 10 (default 1)",
    )
    pace.add_argument("--max", action="store_true", help="no pacing: as fast as the bus takes the frames")
    timing.add_argument(
        "--loop",
        type=integer(LOOPS),
        nargs="?",
        const=0,
        default=1,
        metavar="N",
        help="play N passes; --loop alone: forever",
    )
    timing.add_argument(
        "--start",
        type=number(RECORDING_S),
        default=0.0,
        metavar="S",
        help="begin S seconds after the first frame",
    )
    timing.add_argument(
        "--end", type=number(RECORDING_S), metavar="S", help="end S seconds after the first frame"
    )
    timing.add_argument(
        "--skip-gaps",
        type=number(RECORDING_S),
        metavar="S",
        help="shorten silences longer than S seconds to S",
    )
    select = parser.add_argument_group("selection")
    select.add_argument(
        "--filter",
        action="append",
        default=[],
        metavar="ID[:MASK]",
        help="send only matching IDs (hex with 0x, or decimal; repeatable)",
    )
    select.add_argument(
        "--topic",
        action="append",
        default=[],
        metavar="TOPIC",
        help="play only this /can/* topic (a log's channel), onto the bus of -c (repeatable)",
    )
    select.add_argument(
        "--map",
        action="append",
        default=[],
        metavar="TOPIC=CHANNEL",
        help="play TOPIC onto bus channel CHANNEL (same -i/-b), e.g. /can/vcan0=vcan1 (repeatable)",
    )
    select.add_argument("--no-error-frames", action="store_true", help="do not send recorded error frames")
    add_bus_arguments(parser)
    parser.add_argument("--no-progress", action="store_true", help="no progress bar (shown on a terminal)")
    parser.add_argument("--json", action="store_true", help="print the counts and timing as one JSON object")


def run(args: argparse.Namespace) -> int:
    """Run ``lgp30 replay``: the file's frames onto the bus (or the buses ``--map`` names).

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
        For a bad timing option, ``--filter`` or ``--map``.
    NothingSentError
        If no frame was sent (and the replay was not interrupted).
    """
    timing = {
        "rate": _number(args.rate, "--rate", float),
        "loops": _number(args.loop, "--loop", int),
        "start_s": _number(args.start, "--start", float),
        "end_s": None if args.end is None else _number(args.end, "--end", float),
        "skip_gaps_s": None if args.skip_gaps is None else _number(args.skip_gaps, "--skip-gaps", float),
    }
    check_options(**timing)
    id_filters = [parse_id_filter(text) for text in args.filter]
    mapping = dict(_mapping(item) for item in args.map)
    topics = list(dict.fromkeys([*args.topic, *mapping])) or None
    source = open_frames(args.file, topics)
    stop = threading.Event()
    show = not args.no_progress and sys.stderr.isatty()
    with ExitStack() as stack:
        default_bus = None
        if not mapping or set(args.topic) - set(mapping):
            default_bus = stack.enter_context(bus_from_args(args))
        buses = {
            channel: stack.enter_context(
                bus_from_args(argparse.Namespace(**{**vars(args), "channel": channel}))
            )
            for channel in dict.fromkeys(mapping.values())
        }
        stack.enter_context(stop_on_signals(stop))
        bar = stack.enter_context(
            tqdm(
                total=_total(args.file, topics, timing, id_filters) if show else None,
                unit=" frames",
                unit_scale=True,
                file=sys.stderr,
                disable=not show,
                leave=False,
            )
        )
        stats = replay(
            source,
            default_bus,
            realtime=not args.max,
            id_filters=id_filters,
            error_frames=not args.no_error_frames,
            routes={topic: buses[channel] for topic, channel in mapping.items()},
            stop=stop,
            progress=bar.update,
            **timing,
        )
    if source.lost:
        print(f"lgp30 replay: {source.name}: {source.lost}", file=sys.stderr)
    print(f"lgp30 replay: {_closing_line(stats)}", file=sys.stderr)
    if args.json:
        print(json.dumps(stats.as_dict()))
    if stats.sent == 0 and not stats.interrupted:
        raise NothingSentError(f"no frame of {source.name} was sent ({stats.skipped} read and skipped)")
    return 0


def _total(path: str, topics: list[str] | None, timing: dict, id_filters: list) -> int | None:
    """Frames the replay will send, for the bar's percentage and ETA: the MCAP summary's count times
    the passes; None (a bare count) for a log, an endless --loop, or a --start/--end/--filter cut."""
    if timing["loops"] == 0 or timing["start_s"] or timing["end_s"] is not None or id_filters:
        return None
    frames = recorded_frames(path, topics)
    return None if frames is None else frames * timing["loops"]


def _number(text: str, name: str, kind: Callable[[str], Any]) -> Any:
    try:
        return kind(text)
    except ValueError:
        raise ParameterError(f"{name} = {text!r} is not a number") from None


def _mapping(item: str) -> tuple[str, str]:
    topic, sep, channel = item.partition("=")
    if not sep or not topic.strip() or not channel.strip():
        raise ParameterError(f"--map {item!r} is not TOPIC=CHANNEL (e.g. /can/vcan0=vcan1)")
    return topic.strip(), channel.strip()


def _closing_line(stats: ReplayStats) -> str:
    passes = f"{stats.passes} pass" + ("" if stats.passes == 1 else "es")
    line = (
        f"sent {stats.sent} frames ({stats.refused} refused, {stats.skipped} skipped) in "
        f"{stats.wall_ns / 1e9:.3f} s for {stats.recorded_ns / 1e9:.3f} s recorded, {passes}"
    )
    if stats.lateness.count:
        p50, p99 = (stats.lateness.quantile_ns(q) / 1e3 for q in (0.5, 0.99))
        line += f"; late p50 {p50:.1f} us, p99 {p99:.1f} us, max {stats.lateness.max_ns / 1e3:.1f} us"
    return line + ("; interrupted" if stats.interrupted else "")
