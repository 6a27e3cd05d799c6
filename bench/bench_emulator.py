"""Bench P3: the emulator's real-time cycle jitter (1 kHz TorqueBridge) and its fast-mode frames/s.

- jitter: the rig (default scenario) with a real-time :class:`bridge.publisher.Publisher` onto a
  virtual bus whose sender stamps each frame with the wall clock at send (``preserve_timestamps=
  False``); the 0x100 frames are read back after the run (nothing competes with the publisher).
  Frame ``k`` is due ``k`` ms after the first: the schedule offset is ``(t_k - t_0) - k ms``, the
  timing error its distance from the median offset (p50/p99), and the interval jitter
  ``|t_k - t_(k-1) - 1 ms|``, after the first :data:`WARMUP_FRAMES` frames.
- fast mode: ``Rig.step()`` in a loop with a fast publisher, onto a virtual bus with a listener
  (as ``lgp30 run``) and onto a null bus (no bus cost), frames/s of each; and where the time of a
  step goes (cProfile, cumulative per part).
- the whole chain: ``lgp30 run --no-record`` in-process, fast mode's direct hand-over of the
  frames to the logger against ``--via-bus`` (the path before it), interleaved in the same run;
- bounds of fast mode: python-can's ``VirtualBus.send`` alone per frame (a prepared message onto a
  bus with a listener), and the plant with its driver alone per physics step (no instruments, no
  frames); each caps the frames/s whatever the rest costs.
- where a step goes: the rig onto a hand-over bus (as ``lgp30 run``) sending nothing, sending
  every message, and sending TorqueBridge or K3GNDisplay alone, beside the plant and driver alone,
  in turns; a message's cost a frame is its step's CPU over the rig's sending nothing (K3GNDisplay's
  holds the gateway's poll of the meter, the protocol bytes both ways).
- compiled against pure Python: the rig's step (null bus) and the whole chain (hand-over) in a
  process of each build, in turns (:mod:`daq.native`: the source build imports the compiled
  modules from their source), and the step profile, in the source build (cProfile cannot see into
  compiled functions). Everything above runs in the build installed.

Run: ``.venv/bin/python -m bench.bench_emulator [--quick]``.
"""

from __future__ import annotations

import argparse
import cProfile
import json
import pstats
import subprocess
import sys
import threading
import time
from collections.abc import Callable

import can
import numpy as np

from bench.measure import interleaved, json_main, timed
from bridge.bus import open_bus
from bridge.dbc import load_database
from bridge.handover import HandOverBus
from bridge.publisher import Publisher, Schedule
from bridge.rig import Rig
from daq.cli import run as run_command
from daq.native import build_status
from model.plant import FieldRun
from model.scenario import load_scenario

SCENARIO = "26kn-15pct-12kmh"
NS_PER_MS = 1_000_000
#: 0x100 frames left out at the start of a real-time run: the publisher's clock starts when it is
#: built, before the rig's set-up, so the first frames leave late and catch up
WARMUP_FRAMES = 100
#: the message timed alone by :func:`step_split`: the 1 kHz frame (82 % of them; the others' steps
#: differ from none by less than the noise)
SPLIT_MESSAGE = "TorqueBridge"
#: polls of the K3GN meter timed by :func:`step_split`, at the rate the rig makes them (one a
#: K3GNDisplay frame, every 100 steps: a difference of steps would be 1 % of them, within the noise)
POLLS = 200
#: parts of a rig step for the profile: label -> (file suffix, function name)
STEP_PARTS = {
    "plant (FieldRun.step)": ("field_run.py", "step"),
    "driver": ("driver.py", "command"),
    "torque transducer": ("torque.py", "update"),
    "radar": ("radar.py", "update"),
    "pickup": ("pickup.py", "update"),
    "K3GN meter + conditioner": ("meter.py", "update"),
    "K3GN gateway poll": ("k3gn_gateway.py", "poll"),
    "publisher.send": ("publisher.py", "send"),
}


class NullBus(can.BusABC):
    """A bus that takes every frame and does nothing (the publisher's cost without python-can's)."""

    def __init__(self) -> None:
        super().__init__(channel="null")

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        """Drop the frame."""

    def _recv_internal(self, timeout: float | None) -> tuple[None, bool]:
        return None, False


def _rig(bus: can.BusABC, realtime: bool) -> Rig:
    return Rig(load_scenario(SCENARIO), Publisher(bus, realtime=realtime))


def jitter(seconds: float) -> dict:
    """Real-time run of ``seconds``: lateness and interval jitter of the 1 ms message [ms]."""
    channel = f"bench-jitter-{time.monotonic_ns()}"
    sender = open_bus("virtual", channel, preserve_timestamps=False)
    receiver = open_bus("virtual", channel)
    bridge_id = load_database().get_message_by_name("TorqueBridge").frame_id
    try:
        rig = _rig(sender, realtime=True)
        steps = round(seconds * 1e9 / rig.run.dt_ns)
        rig.run_to_end(max_steps=steps)
        stamps = []
        while (message := receiver.recv(timeout=0)) is not None:
            if message.arbitration_id == bridge_id:
                stamps.append(message.timestamp)
    finally:
        sender.shutdown()
        receiver.shutdown()
    stamps = stamps[WARMUP_FRAMES:]
    t_ns = np.round((np.asarray(stamps) - stamps[0]) * 1e9).astype(np.int64)
    offset = t_ns - np.arange(t_ns.size, dtype=np.int64) * NS_PER_MS
    error = np.abs(offset - np.median(offset))
    interval = np.abs(np.diff(t_ns) - NS_PER_MS)
    return {
        "frames": int(t_ns.size),
        "error_p50_ms": float(np.percentile(error, 50)) / 1e6,
        "error_p99_ms": float(np.percentile(error, 99)) / 1e6,
        "error_max_ms": float(error.max()) / 1e6,
        "interval_jitter_p50_ms": float(np.percentile(interval, 50)) / 1e6,
        "interval_jitter_p99_ms": float(np.percentile(interval, 99)) / 1e6,
        "publisher_max_late_ms": rig.publisher.max_late_ns / 1e6,
    }


def fast_rate(steps: int, repeats: int, virtual: bool) -> dict:
    """Frames/s of ``steps`` fast-mode rig steps onto a virtual bus (with a listener) or a null bus."""
    results = []

    def once() -> None:
        if virtual:
            channel = f"bench-fast-{time.monotonic_ns()}"
            sender, listener = open_bus("virtual", channel), open_bus("virtual", channel)
        else:
            sender, listener = NullBus(), None
        try:
            rig = _rig(sender, realtime=False)
            rig.run_to_end(max_steps=steps)
            results.append(rig.publisher.frames_sent)
        finally:
            sender.shutdown()
            if listener is not None:
                listener.shutdown()

    timing = timed(once, repeats)
    frames = int(np.median(results))
    return {
        "frames": frames,
        "frames_per_s": frames / timing.wall_s,
        "frames_per_cpu_s": frames / timing.cpu_s,
        "steps_per_cpu_s": steps / timing.cpu_s,
    }


def bounds(frames: int, steps: int) -> dict[str, float]:
    """CPU [us] of ``VirtualBus.send`` per frame and of the plant + driver per step (best of 3)."""
    channel = f"bench-send-{time.monotonic_ns()}"
    sender, listener = open_bus("virtual", channel), open_bus("virtual", channel)
    message = can.Message(arbitration_id=0x100, data=bytes(8), is_extended_id=False)
    send_s = []
    try:
        for _ in range(3):
            start = time.process_time()
            for _ in range(frames):
                sender.send(message)
            send_s.append(time.process_time() - start)
            while listener.recv(timeout=0) is not None:
                pass
    finally:
        sender.shutdown()
        listener.shutdown()
    plant_s = []
    for _ in range(3):
        run = FieldRun(load_scenario(SCENARIO))
        start = time.process_time()
        for _ in range(steps):
            run.step(run.driver.command(run.t_ns, 3.6 * run.speed_mps))  # display = true speed
        plant_s.append(time.process_time() - start)
    return {"send_us": 1e6 * min(send_s) / frames, "plant_step_us": 1e6 * min(plant_s) / steps}


def step_split(steps: int, repeats: int) -> dict:
    """CPU [us] of a fast-mode rig step onto a hand-over bus (as ``lgp30 run``): the plant and driver
    alone, the rig sending nothing (plant, driver, instruments, K3GN), and the rig with all its
    messages; a frame of :data:`SPLIT_MESSAGE` sent alone, over the rig's sending nothing; and the
    gateway's poll of the meter (what a K3GNDisplay frame holds), :data:`POLLS` of them timed
    directly after the run. Set-up untimed, in turns, medians of ``repeats``."""
    scenario = load_scenario(SCENARIO)
    full = Schedule.from_database(FieldRun(scenario).dt_ns)
    schedules = {
        "none": Schedule({}, full.step_ns),
        "all": full,
        SPLIT_MESSAGE: Schedule({SPLIT_MESSAGE: full.cycle_ns[SPLIT_MESSAGE]}, full.step_ns),
    }
    cpu_s: dict[str, list[float]] = {name: [] for name in ["plant + driver", *schedules]}
    poll_s: list[float] = []
    frames_per_step: dict[str, float] = {}
    for _ in range(repeats):
        run = FieldRun(scenario)
        start = time.process_time()
        for _ in range(steps):
            run.step(run.driver.command(run.t_ns, 3.6 * run.speed_mps))  # display = true speed
        cpu_s["plant + driver"].append(time.process_time() - start)
        for name, schedule in schedules.items():
            bus = HandOverBus(f"bench-split-{name}")
            rig = Rig(scenario, Publisher(bus, realtime=False))
            rig.schedule = schedule
            start = time.process_time()
            done = rig.run_to_end(max_steps=steps)
            cpu_s[name].append(time.process_time() - start)
            frames_per_step[name] = rig.publisher.frames_sent / done
            if name == "none":
                start = time.process_time()
                for _ in range(POLLS):
                    rig.gateway.poll()
                poll_s.append((time.process_time() - start) / POLLS)
            bus.shutdown()
    step_us = {name: 1e6 * float(np.median(times)) / steps for name, times in cpu_s.items()}
    return {
        "plant_driver_us": step_us["plant + driver"],
        "no_messages_us": step_us["none"],
        "all_messages_us": step_us["all"],
        "frames_per_step": frames_per_step["all"],
        "frame_us": {
            SPLIT_MESSAGE: (step_us[SPLIT_MESSAGE] - step_us["none"]) / frames_per_step[SPLIT_MESSAGE]
        },
        "k3gn_poll_us": 1e6 * float(np.median(poll_s)),
    }


def step_profile(steps: int) -> dict[str, float]:
    """Share of a fast-mode step's time in each of :data:`STEP_PARTS` (cProfile cumulative)."""
    bus = NullBus()
    rig = _rig(bus, realtime=False)
    profile = cProfile.Profile()
    profile.runcall(rig.run_to_end, max_steps=steps)
    bus.shutdown()
    stats = pstats.Stats(profile).stats  # type: ignore[attr-defined]
    total = sum(row[2] for row in stats.values())  # every function's own time
    shares = {}
    for label, (suffix, name) in STEP_PARTS.items():
        shares[label] = (
            sum(row[3] for (path, _, func), row in stats.items() if path.endswith(suffix) and func == name)
            / total
        )
    return shares


def whole_chain(distance_m: float, repeats: int) -> dict:
    """``lgp30 run --no-record`` in-process (rig, instruments, K3GN, logger, model): fast mode's direct
    hand-over against ``--via-bus`` (python-can's virtual bus and a receive thread), in turns."""
    parser = argparse.ArgumentParser()
    run_command.add_arguments(parser)
    frames = {}

    def chain(*extra: str) -> Callable[[], None]:
        args = parser.parse_args(["--distance", repr(distance_m), "--no-record", *extra])

        def work() -> None:
            frames[extra] = run_command.run_chain(args, stop=threading.Event())[0]["frames_received"]

        return work

    works = {"hand_over": chain(), "via_bus": chain("--via-bus")}
    for work in works.values():  # warm-up: imports and the model's set-up are not the chain's cost
        work()
    t = interleaved(works, repeats)
    n = frames[()]
    return {
        "frames": n,
        "same_frames": frames[()] == frames[("--via-bus",)],
        **{f"{k}_frames_per_s": n / v.wall_s for k, v in t.items()},
        **{f"{k}_frames_per_cpu_s": n / v.cpu_s for k, v in t.items()},
        "ratio": t["via_bus"].wall_s / t["hand_over"].wall_s,
        "ratio_cpu": t["via_bus"].cpu_s / t["hand_over"].cpu_s,
    }


#: a process of one build (argv: 'compiled' or 'source', steps, distance [m]) printing build_figures()
BUILD_CHILD = """
import json, sys
from daq.native import prefer_source
if sys.argv[1] == "source":
    prefer_source()
from bench.bench_emulator import build_figures
print(json.dumps(build_figures(int(sys.argv[2]), float(sys.argv[3]), sys.argv[1] == "source")))
"""


def build_figures(steps: int, distance_m: float, profile: bool) -> dict:
    """In this process's build: CPU of a rig step (null bus) and the whole chain's frames/s; the profile."""
    parser = argparse.ArgumentParser()
    run_command.add_arguments(parser)
    args = parser.parse_args(["--distance", repr(distance_m), "--no-record"])
    run_command.run_chain(args, stop=threading.Event())  # warm-up: imports and the model's set-up
    frames = []
    chain = timed(lambda: frames.append(run_command.run_chain(args, stop=threading.Event())[0]), 1)
    null = fast_rate(steps, 1, virtual=False)
    return {
        "build": build_status(),
        "step_us_cpu": 1e6 / null["steps_per_cpu_s"],
        "chain_frames": frames[0]["frames_received"],
        "chain_force_kn": frames[0]["tractive_force_kn_mean"],
        "chain_frames_per_s": frames[0]["frames_received"] / chain.wall_s,
        "profile_share": step_profile(steps // 2) if profile else None,
    }


def builds(steps: int, distance_m: float, repeats: int) -> dict:
    """The compiled build against the source, one process of each in turns; medians of ``repeats``."""
    runs: dict[str, list[dict]] = {"compiled": [], "source": []}
    for _ in range(repeats):
        for build, results in runs.items():
            done = subprocess.run(
                [sys.executable, "-c", BUILD_CHILD, build, str(steps), repr(distance_m)],
                capture_output=True,
                text=True,
                check=True,
            )
            results.append(json.loads(done.stdout))
    out: dict = {}
    for build, results in runs.items():
        out[build] = {
            "build": results[0]["build"],
            "step_us_cpu": float(np.median([r["step_us_cpu"] for r in results])),
            "chain_frames_per_s": float(np.median([r["chain_frames_per_s"] for r in results])),
        }
    summaries = {(r["chain_frames"], r["chain_force_kn"]) for rs in runs.values() for r in rs}
    out["same_summary"] = len(summaries) == 1
    out["step_ratio"] = out["source"]["step_us_cpu"] / out["compiled"]["step_us_cpu"]
    out["chain_ratio"] = out["compiled"]["chain_frames_per_s"] / out["source"]["chain_frames_per_s"]
    out["profile_share"] = runs["source"][0]["profile_share"]
    return out


def run(quick: bool = False) -> dict:
    """Jitter of a few real-time seconds; fast-mode rates (median of runs); compiled against source."""
    steps = 5_000 if quick else 20_000
    repeats = 3
    virtual = fast_rate(steps, repeats, virtual=True)
    null = fast_rate(steps, repeats, virtual=False)
    return {
        "jitter": jitter(2.0 if quick else 5.0),
        "fast_virtual": virtual,
        "fast_null": null,
        "step_us_null_cpu": 1e6 / null["steps_per_cpu_s"],
        "frames_per_step": null["frames"] / steps,
        "bounds": bounds(50_000 if quick else 200_000, steps),
        "step_split": step_split(steps, repeats),
        "chain": whole_chain(20.0 if quick else 60.0, 3),
        "builds": builds(steps, 20.0 if quick else 60.0, 1 if quick else 3),
    }


def main() -> None:
    json_main(run, __doc__, "2 s of real time, fewer steps")


if __name__ == "__main__":
    main()
