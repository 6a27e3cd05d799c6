"""Bench P2: frames/s the live logger sustains from a virtual bus with zero loss, and its latency.

A sender thread puts the frames of a real emulator run (:func:`bench.recordings.source_recording`,
recorded timestamps kept: ``preserve_timestamps``) onto a python-can virtual bus; the logger is what
``lgp30 log --record X.mcap --rerun save X.rrd`` runs: :func:`daq.live.log_bus` feeding a
:class:`daq.pipeline.Pipeline` whose sinks are the MCAP recorder (live clock) and the Rerun
dashboard in save mode, in this process (one GIL, as ``lgp30 run``) but for the dashboard's own
process (:class:`daq.dashboard.process.DashboardProcess`) and the identification's refits in the
logger's worker process (``offload_refits``, as ``lgp30 log``).

- logger alone: every frame is sent before the logger starts (the virtual bus queues them); frames/s
  = frames / (logger start to the last frame processed). This is what the logger sustains.
- concurrent: the sender thread sends as fast as it can while the logger runs (as in ``lgp30 run``:
  one GIL, and python-can's ``VirtualBus.send`` deep-copies each message, so the sender's cost
  counts); frames/s = frames / (first send to the last frame processed).
- latency: the sender paces the frames at each of :data:`LATENCY_RATES` (bursts each millisecond).
  A window closes when the first frame at or after its end arrives; its latency is from that
  frame's send to the later of two moments: the pipeline has handed the window to its sinks (a
  probe sink last in the list), and the dashboard's process has handed it to Rerun (its stamps,
  :meth:`~daq.dashboard.process.DashboardProcess.time_windows`; one clock in both processes).
  p50/p99 over all windows of a run of ``LATENCY_RUN_S``, and of at least ``LATENCY_MIN_FRAMES``
  frames; the medians of :data:`LATENCY_REPEATS` such runs.

Every run reports the counts that show nothing was lost: received, decoded, counter gaps, queue
overflow.

- where a batch's time goes: the same pipeline and sinks fed, in this thread and without a bus, the
  batches a paced run at 20 k frames/s hands it (:data:`STAGE_BATCH_FRAMES` frames, two to three
  windows: the paced runs play the rig's simulated time 16 times faster than it ran, so a 100 ms
  window closes every 6 ms); CPU per batch of each stage (each method timed with
  ``time.thread_time``; a batch's whole CPU beside their sum).

Run: ``.venv/bin/python -m bench.bench_live [--quick]``; ``--latency RATE ... [--repeat N]`` runs only
the paced latency runs at those rates (``N`` runs each, medians of their p50/p99); ``--refits both``
runs each with the refits inline and in the worker, in turns.
"""

from __future__ import annotations

import argparse
import json
import threading
import time
from collections.abc import Callable
from pathlib import Path

import can
import numpy as np

from bench.measure import percentiles_ms
from bench.recordings import CACHE_DIR, load_source, source_recording
from bridge.bus import open_bus
from bridge.frames import frames_from_messages
from daq.analyze import recorded_setup
from daq.cli._sinks import open_sinks
from daq.comparison import ModelComparison
from daq.dashboard.options import DEFAULT_WINDOW_S
from daq.live import log_bus
from daq.mcapio import RecordingReader
from daq.pipeline import Pipeline, Sink
from daq.records import FrameBatch, WindowBatch
from daq.sinks import DashboardSink

#: paced rates of the latency runs [frames/s]: the rig's own (~1.2 k/s), 20 k/s, the P2 target
LATENCY_RATES = (1_221, 20_000, 50_000)
#: runs per paced rate in the whole bench (medians of their p50/p99): one p99 moves by half between
#: runs on this shared machine; the run at the rig's rate takes 50 s, the others 4 s
LATENCY_REPEATS = {1_221: 1, 20_000: 5, 50_000: 3}
#: length of each paced run [s], and its least number of frames (about 700 windows, for a p99 that
#: is not just the slowest few)
LATENCY_RUN_S = 10.0
LATENCY_MIN_FRAMES = 60_000
#: frames per batch of the stage breakdown: what the logger takes at once at 20 k frames/s (median
#: of a paced run here: 260 to 300 frames, two or three windows)
STAGE_BATCH_FRAMES = 300
#: the stages of the breakdown: label -> (path of the object from the pipeline, method)
STAGES = {
    "dashboard windows": ("sinks.DashboardSink", "write_windows"),
    "dashboard frames": ("sinks.DashboardSink", "write_frames"),
    "dashboard bus stats": ("sinks.DashboardSink", "write_bus_stats"),
    "MCAP frames": ("sinks.RecorderSink", "write_frames"),
    "MCAP windows": ("sinks.RecorderSink", "write_windows"),
    "MCAP bus stats": ("sinks.RecorderSink", "write_bus_stats"),
    "window close": ("windows", "emit"),
    "window add": ("windows", "add"),
    "model comparison": ("comparison", "compare"),
    "measured mobility": ("mobility", "classify"),
    "decode": ("decoder", "decode"),
    "counter gaps": ("counters", "gaps"),
    "identification": ("identification", "add"),
    "summary": ("summary", "add"),
}


def paced_count(rate: float, available: int, quick: bool) -> int:
    """Frames of a paced run at ``rate`` [frames/s]: ``LATENCY_RUN_S`` of them, at least
    ``LATENCY_MIN_FRAMES``, at most ``available`` (half of each with ``quick``)."""
    scale = 0.5 if quick else 1.0
    return min(available, round(max(rate * LATENCY_RUN_S, LATENCY_MIN_FRAMES) * scale))


class HandOffProbe(Sink):
    """A sink, last in the list: when each window batch was handed on [perf_counter ns], and its ends.

    It takes each batch in one call, as the dashboard does: its i-th entry and the dashboard's i-th
    stamp are the same windows.
    """

    interleaved = False

    def __init__(self) -> None:
        self.handed: list[tuple[int, np.ndarray]] = []

    def write_windows(self, windows: WindowBatch) -> None:
        self.handed.append((time.perf_counter_ns(), windows.t_ns.copy()))


def _messages(frames: FrameBatch) -> list[can.Message]:
    raw = frames.data.tobytes()
    return [
        can.Message(
            timestamp=t / 1e9,
            arbitration_id=i,
            is_extended_id=False,
            dlc=d,
            data=raw[8 * k : 8 * k + d],
            check=False,
        )
        for k, (t, i, d) in enumerate(
            zip(frames.t_ns.tolist(), frames.arbitration_id.tolist(), frames.dlc.tolist(), strict=True)
        )
    ]


def _send(bus: can.BusABC, messages: list[can.Message], rate: float | None, sent_ns: list[int]) -> None:
    """Send ``messages``, at ``rate`` [frames/s] in bursts of a millisecond, or as fast as possible."""
    clock = time.perf_counter_ns
    burst = max(1, round((rate or 0) / 1000))
    start = clock()
    for index, message in enumerate(messages):
        if rate is not None and index % burst == 0:
            deadline = start + round(index / rate * 1e9)
            while (left := deadline - clock()) > 0:
                time.sleep(left / 1e9 if left > 200_000 else 0)
        bus.send(message)
        sent_ns.append(clock())


def _logger(source_path: Path, record: Path, *extra: Sink, offload_refits: bool = True) -> Pipeline:
    """The pipeline of ``lgp30 log --record RECORD --rerun save RECORD.rrd`` for the recording's
    setup, with the sinks ``extra`` last; each run (and each repeat) overwrites its files."""
    with RecordingReader(source_path) as reader:
        calibration, site = recorded_setup(reader)
    args = argparse.Namespace(
        rerun=["save", str(record.with_suffix(".rrd"))],
        rerun_bind="127.0.0.1",
        rerun_window=DEFAULT_WINDOW_S,
        force=True,
    )
    sinks = [*open_sinks(args, record, {}, None, channel="virtual", live=True), *extra]
    return Pipeline(calibration, ModelComparison(site), sinks, offload_refits=offload_refits)


def logger_run(
    source_path: Path,
    messages: list[can.Message],
    rate: float | None,
    tag: str,
    *,
    prefill: bool = False,
    offload_refits: bool = True,
) -> dict:
    """One run: sender thread -> virtual bus -> logger with MCAP + Rerun (save) sinks.

    ``rate``: paced sender [frames/s], None as fast as possible; ``prefill``: send all, then log;
    ``offload_refits``: the refits in the worker process (as ``lgp30 log``), else inline.
    """
    channel = f"bench-live-{tag}-{time.monotonic_ns()}"
    sender, receiver = open_bus("virtual", channel), open_bus("virtual", channel)
    record = CACHE_DIR / f"live-{tag}.mcap"
    probe = HandOffProbe()
    pipeline = _logger(source_path, record, probe, offload_refits=offload_refits)
    (dashboard,) = [sink.dashboard for sink in pipeline.sinks if isinstance(sink, DashboardSink)]
    dashboard.time_windows()
    sent_ns: list[int] = []
    done: dict[str, int] = {}

    def send() -> None:
        _send(sender, messages, rate, sent_ns)
        done["frames"] = len(sent_ns)

    thread = threading.Thread(target=send, name="bench-sender", daemon=True)
    try:
        thread.start()
        if prefill:
            thread.join()
        started_ns = time.perf_counter_ns()
        result = log_bus(
            receiver, pipeline, stop=threading.Event(), expected_frames=lambda: done.get("frames")
        )
        finished_ns = time.perf_counter_ns()
        thread.join()
        pipeline.finish(str(record))
    finally:
        sender.shutdown()
        receiver.shutdown()
    return {
        "elapsed_s": (finished_ns - (started_ns if prefill else sent_ns[0])) / 1e9,
        "sent": len(sent_ns),
        "received": result.received,
        "decoded": pipeline.stats.decoded,
        "lost": pipeline.stats.lost_total,
        "queue_overflow": result.overflow,
        "latency_ns": _latencies(messages, sent_ns, probe.handed, dashboard.windows_shown_ns or []),
    }


def _latencies(
    messages: list[can.Message],
    sent_ns: list[int],
    handed: list[tuple[int, np.ndarray]],
    shown_ns: list[int],
) -> np.ndarray:
    """Per window: the later of its hand-off to the sinks and its hand-off to Rerun in the
    dashboard's process, minus the send instant of the frame that closed it [ns]."""
    if len(shown_ns) != len(handed):
        counts = f"the dashboard stamped {len(shown_ns)} window batches, the probe saw {len(handed)}"
        raise RuntimeError(counts)
    frame_t = np.array([round(m.timestamp * 1e9) for m in messages], np.int64)
    sends = np.asarray(sent_ns, np.int64)
    out = []
    for (handed_ns, ends), shown in zip(handed, shown_ns, strict=True):
        at_ns = max(handed_ns, shown)
        closing = np.searchsorted(frame_t, ends, side="left")
        closed = closing < sends.size  # the last windows are closed by finish(), not by a frame
        out.append(at_ns - sends[closing[closed]])
    return np.concatenate(out) if out else np.zeros(0, np.int64)


def _stage_targets(pipeline: Pipeline, path: str) -> list[object]:
    """The objects a :data:`STAGES` path names: a pipeline attribute, or its sinks of a class."""
    if path.startswith("sinks."):
        return [sink for sink in pipeline.sinks if type(sink).__name__ == path.removeprefix("sinks.")]
    return [getattr(pipeline, path)]


def stage_costs(
    source_path: Path, messages: list[can.Message], batch_frames: int = STAGE_BATCH_FRAMES
) -> dict:
    """CPU per batch [ms] of each of :data:`STAGES`, and of the whole ``Pipeline.process``, over the
    frames of ``messages`` in batches of ``batch_frames`` (sinks as :func:`logger_run`'s)."""
    record = CACHE_DIR / "live-stages.mcap"
    pipeline = _logger(source_path, record)
    spent_ns = dict.fromkeys(STAGES, 0)

    def timed_method(label: str, method: Callable) -> Callable:
        def call(*args: object, **kwargs: object) -> object:
            start = time.thread_time_ns()
            try:
                return method(*args, **kwargs)
            finally:
                spent_ns[label] += time.thread_time_ns() - start

        return call

    for label, (path, name) in STAGES.items():
        for target in _stage_targets(pipeline, path):
            setattr(target, name, timed_method(label, getattr(target, name)))
    batches = [
        frames_from_messages(messages[i : i + batch_frames]) for i in range(0, len(messages), batch_frames)
    ]
    windows = 0
    start = time.thread_time_ns()
    for batch in batches:
        closed = pipeline.process(batch)
        windows += 0 if closed is None else len(closed)
    total_ns = time.thread_time_ns() - start
    pipeline.finish(str(record))
    per_batch = {label: spent / len(batches) / 1e6 for label, spent in spent_ns.items()}
    return {
        "batch_frames": batch_frames,
        "batches": len(batches),
        "windows_per_batch": windows / len(batches),
        "process_ms": total_ns / len(batches) / 1e6,
        "stages_ms": dict(sorted(per_batch.items(), key=lambda item: -item[1])),
    }


def _rate(runs: list[dict]) -> float:
    return float(np.median([r["received"] / r["elapsed_s"] for r in runs]))


def run(quick: bool = False) -> dict:
    """Throughput alone and concurrent (medians of runs) and latency at each paced rate (medians of
    :data:`LATENCY_REPEATS` runs, :func:`latency_only`)."""
    path = source_recording()
    source = load_source(path)
    if not np.all(np.diff(source.frames.t_ns) >= 0):
        raise RuntimeError(f"{path}: frames are not in time order; the latency mapping needs them sorted")
    messages = _messages(source.frames)
    if quick:
        messages = messages[:30_000]
    repeats = 2 if quick else 3
    alone = [logger_run(path, messages, None, "alone", prefill=True) for _ in range(repeats)]
    concurrent = [logger_run(path, messages, None, "concurrent") for _ in range(repeats)]
    paced: dict[str, dict] = {}
    for rate in LATENCY_RATES:
        paced |= latency_only([rate], 1 if quick else LATENCY_REPEATS[rate], quick, messages=messages)
    stages = stage_costs(path, messages[: paced_count(20_000, len(messages), quick)])
    runs = [*alone, *concurrent]
    return {
        "frames": len(messages),
        "alone_frames_per_s": _rate(alone),
        "concurrent_frames_per_s": _rate(concurrent),
        "runs": repeats,
        "lost": max([r["lost"] for r in runs] + [p["lost"] for p in paced.values()]),
        "queue_overflow": max(
            [r["queue_overflow"] for r in runs] + [p["queue_overflow"] for p in paced.values()]
        ),
        "all_received": all(r["received"] == r["sent"] == r["decoded"] for r in runs)
        and all(p["all_received"] for p in paced.values()),
        "stages": stages,
        **paced,
    }


def latency_only(
    rates: list[float],
    repeat: int,
    quick: bool = False,
    refits: tuple[str, ...] = ("worker",),
    messages: list[can.Message] | None = None,
) -> dict:
    """Only the paced runs: per rate and way of making the refits (``"worker"``, ``"inline"``, taken
    in turns), the p50/p99/max of each of ``repeat`` runs and the medians of p50/p99 [ms]
    (``messages``: those of the source recording, read again if None)."""
    path = source_recording()
    if messages is None:
        messages = _messages(load_source(path).frames)
    out = {}
    for rate in rates:
        count = paced_count(rate, len(messages), quick)
        runs: dict[str, list[dict]] = {way: [] for way in refits}
        for _ in range(repeat):
            for way in refits:
                result = logger_run(
                    path, messages[:count], rate, f"paced-{rate:g}-{way}", offload_refits=way == "worker"
                )
                runs[way].append(result)
        for way, done in runs.items():
            latency = [percentiles_ms(r["latency_ns"]) for r in done]
            key = f"paced_{rate:g}" if refits == ("worker",) else f"paced_{rate:g}_{way}"
            out[key] = {
                "frames": count,
                "windows": [int(r["latency_ns"].size) for r in done],
                "achieved_per_s": [round(r["received"] / r["elapsed_s"]) for r in done],
                "lost": max(r["lost"] for r in done),
                "queue_overflow": max(r["queue_overflow"] for r in done),
                "all_received": all(r["received"] == r["sent"] == r["decoded"] for r in done),
                **{f"latency_{k}": [round(lat[k], 2) for lat in latency] for k in ("p50_ms", "p99_ms")},
                "latency_max_ms": [round(float(r["latency_ns"].max()) / 1e6, 2) for r in done],
                **{
                    f"median_latency_{k}": round(float(np.median([lat[k] for lat in latency])), 2)
                    for k in ("p50_ms", "p99_ms")
                },
            }
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--quick", action="store_true", help="30 000 frames, fewer runs; half-length paced runs"
    )
    parser.add_argument(
        "--latency",
        type=float,
        nargs="+",
        metavar="RATE",
        help="only the paced latency runs, at these rates [frames/s]",
    )
    parser.add_argument("--repeat", type=int, default=1, metavar="N", help="runs per rate of --latency")
    parser.add_argument(
        "--refits",
        choices=("worker", "inline", "both"),
        default="worker",
        help="--latency: the refits in the worker process (as lgp30 log), inline, or both in turns",
    )
    args = parser.parse_args()
    if args.repeat < 1:
        parser.error(f"--repeat: must be >= 1, got {args.repeat}")
    if args.latency is not None and not all(rate > 0 for rate in args.latency):
        parser.error(f"--latency: rates must be > 0 frames/s, got {args.latency}")
    if args.latency is None:
        result = run(args.quick)
    else:
        ways = ("inline", "worker") if args.refits == "both" else (args.refits,)
        result = latency_only(args.latency, args.repeat, args.quick, ways)
    print(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
