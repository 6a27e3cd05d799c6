"""Send recorded frames onto a bus with their recorded timing, paced by absolute deadlines.

A frame recorded at ``t`` leaves at the deadline ``pass_start + (t - origin) / rate - skipped`` of a
monotonic clock, where ``origin`` is the first frame of the file plus ``start_s`` and ``skipped`` the
silences shortened by ``skip_gaps_s``. The player sleeps until about 1 ms before a deadline and spins
the rest (as :class:`bridge.publisher.Publisher`), so errors never add up: a late frame makes no later
frame late. The frame keeps its recorded ``timestamp``; a virtual bus with ``preserve_timestamps``
hands it on.
"""

from __future__ import annotations

import itertools
import math
import threading
import time
from collections.abc import Callable, Iterable, Mapping, Sequence

import can

from bridge.bus import bus_error
from bridge.pacing import interface_gone, wait_until
from daq.replay.filters import IdFilter
from daq.replay.stats import ReplayStats
from model.constants import NS_PER_S
from model.errors import ParameterError

#: slack of the --start/--end bounds [ns]: a float timestamp of epoch time [s] is only ~0.24 us exact
BOUND_SLACK_NS = 1_000


def replay(
    frames: Iterable[can.Message],
    bus: can.BusABC | None,
    *,
    rate: float = 1.0,
    realtime: bool = True,
    loops: int = 1,
    start_s: float = 0.0,
    end_s: float | None = None,
    id_filters: Sequence[IdFilter] = (),
    error_frames: bool = True,
    skip_gaps_s: float | None = None,
    routes: Mapping[str, can.BusABC] | None = None,
    stop: threading.Event | None = None,
    progress: Callable[[int], object] | None = None,
    send_timeout_s: float | None = 0.01,
    clock_ns: Callable[[], int] = time.perf_counter_ns,
) -> ReplayStats:
    """Send ``frames`` (time-ordered; iterated afresh for each pass) onto ``bus``.

    Parameters
    ----------
    frames : iterable of can.Message
        Recorded frames; ``timestamp`` [s] is the recorded time.
    bus : can.BusABC or None
        Where frames go unless ``routes`` names their ``channel``; None: only routed frames are sent.
    rate : float, default 1.0
        Playback speed (2: twice as fast) [-].
    realtime : bool, default True
        Wait for each frame's deadline (False: as fast as the bus takes them, ``--max``).
    loops : int, default 1
        Passes over ``frames``; 0 repeats until ``stop`` (or a pass yields nothing).
    start_s, end_s : float
        Play recorded time [first + start_s, first + end_s] of each pass [s] (``end_s`` None: to the end).
    id_filters : sequence of IdFilter, optional
        Send only frames that match one of these (all frames when empty).
    error_frames : bool, default True
        Send error frames too.
    skip_gaps_s : float, optional
        Shorten played silences longer than this to this [s] (None: keep them).
    routes : mapping of str to can.BusABC, optional
        Bus per source channel (``str(frame.channel)``: an MCAP topic, a log's channel).
    stop : threading.Event, optional
        Set it (e.g. from a signal handler) to end after the frame being sent.
    progress : callable, optional
        Called with 1 after each frame handed to a bus.
    send_timeout_s : float or None, default 0.01
        How long ``send`` may block on a full queue before the frame counts as refused [s].
    clock_ns : callable, default time.perf_counter_ns
        Monotonic clock of the deadlines [ns].

    Returns
    -------
    ReplayStats
        Counts, and the lateness of each paced send (send instant minus deadline).

    Raises
    ------
    model.errors.ParameterError
        An option out of range (named as on the command line).
    BusError
        The interface went away (bus-off, unplugged, down).
    """
    check_options(rate=rate, loops=loops, start_s=start_s, end_s=end_s, skip_gaps_s=skip_gaps_s)
    stats = ReplayStats()
    start_ns = round(start_s * NS_PER_S)
    end_ns = None if end_s is None else round(end_s * NS_PER_S)
    gap_ns = None if skip_gaps_s is None else round(skip_gaps_s * NS_PER_S)
    routes = routes or {}
    began = clock_ns()
    pass_start = None
    for _ in itertools.count() if loops == 0 else range(loops):
        played_ns = None
        origin = previous = None
        skipped_ns = 0
        for message in frames:
            t_ns = round(message.timestamp * NS_PER_S)
            if origin is None:
                origin = previous = t_ns + start_ns
            if t_ns < origin - BOUND_SLACK_NS:
                stats.skipped += 1
                continue
            if end_ns is not None and t_ns - (origin - start_ns) > end_ns + BOUND_SLACK_NS:
                break
            if (message.is_error_frame and not error_frames) or (
                id_filters and not any(f.matches(message.arbitration_id) for f in id_filters)
            ):
                stats.skipped += 1
                continue
            target = routes.get(str(message.channel), bus)
            if target is None:
                stats.skipped += 1
                continue
            silence_ns = round((t_ns - previous) / rate)
            if gap_ns is not None and silence_ns > gap_ns:
                skipped_ns += silence_ns - gap_ns
            previous = t_ns
            played_ns = round((t_ns - origin) / rate) - skipped_ns
            if realtime:
                if pass_start is None:  # the clock starts with the first frame in hand, not at the open
                    pass_start = clock_ns() - played_ns
                late_ns = wait_until(pass_start + played_ns, clock_ns, stop)
                if late_ns is None:
                    break
                stats.lateness.add(late_ns)
            elif stop is not None and stop.is_set():
                break
            _send(target, message, send_timeout_s, stats)
            if progress is not None:
                progress(1)
        stats.interrupted = stop is not None and stop.is_set()
        if played_ns is None:
            break
        stats.passes += 1
        stats.recorded_ns += previous - origin
        if stats.interrupted:
            break
        if pass_start is not None:
            pass_start += played_ns
    stats.wall_ns = clock_ns() - began
    return stats


def check_options(
    *, rate: float, loops: int, start_s: float, end_s: float | None, skip_gaps_s: float | None
) -> None:
    """ParameterError, naming the command-line option, for a value :func:`replay` cannot use.

    Parameters
    ----------
    rate : float
        Playback speed, finite and > 0 (``--rate``).
    loops : int
        Passes, >= 0 (``--loop``; 0: forever).
    start_s : float
        Start of the played span, finite and >= 0 (``--start``) [s].
    end_s : float or None
        End of the played span, finite and > ``start_s`` (``--end``; None: to the end) [s].
    skip_gaps_s : float or None
        Longest silence played, finite and > 0 (``--skip-gaps``; None: all kept) [s].

    Raises
    ------
    model.errors.ParameterError
        For the first option out of range, naming it and its value.
    """
    if not (math.isfinite(rate) and rate > 0):
        raise ParameterError(f"--rate = {rate} must be a finite number > 0")
    if loops < 0:
        raise ParameterError(f"--loop = {loops} must be >= 0 (0: forever)")
    if not (math.isfinite(start_s) and start_s >= 0):
        raise ParameterError(f"--start = {start_s} s must be >= 0")
    if end_s is not None and not (math.isfinite(end_s) and end_s > start_s):
        raise ParameterError(f"--end = {end_s} s must be > --start = {start_s} s")
    if skip_gaps_s is not None and not (math.isfinite(skip_gaps_s) and skip_gaps_s > 0):
        raise ParameterError(f"--skip-gaps = {skip_gaps_s} s must be > 0")


def _send(bus: can.BusABC, message: can.Message, timeout_s: float | None, stats: ReplayStats) -> None:
    try:
        bus.send(message, timeout=timeout_s)
    except can.CanOperationError as exc:
        if interface_gone(exc):
            raise bus_error(exc, type(bus).__name__, bus.channel_info, "send on") from exc
        stats.refused += 1
        return
    stats.sent += 1
