"""Helpers shared by the benchmarks: medians of repeated runs, peak memory, the machine, the command line.

This machine is shared and noisy, so every figure is the median of several runs, process CPU time
is given beside wall time where one thread does the work, and ratios compare runs made side by
side (interleaved) in the same invocation.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Timing:
    """Median wall and process CPU time of ``runs`` repeats [s]."""

    wall_s: float
    cpu_s: float
    runs: int


def timed(work: Callable[[], object], repeats: int) -> Timing:
    """Run ``work`` ``repeats`` times; the medians of its wall and process CPU times."""
    walls, cpus = [], []
    for _ in range(repeats):
        wall, cpu = time.perf_counter(), time.process_time()
        work()
        cpus.append(time.process_time() - cpu)
        walls.append(time.perf_counter() - wall)
    return Timing(float(np.median(walls)), float(np.median(cpus)), repeats)


def interleaved(works: dict[str, Callable[[], object]], repeats: int) -> dict[str, Timing]:
    """Time several works in turns (a, b, a, b ...) so that they share the machine's noise."""
    walls: dict[str, list[float]] = {name: [] for name in works}
    cpus: dict[str, list[float]] = {name: [] for name in works}
    for _ in range(repeats):
        for name, work in works.items():
            wall, cpu = time.perf_counter(), time.process_time()
            work()
            cpus[name].append(time.process_time() - cpu)
            walls[name].append(time.perf_counter() - wall)
    return {
        name: Timing(float(np.median(walls[name])), float(np.median(cpus[name])), repeats) for name in works
    }


_PEAK_RSS_PROBE = (
    "import json, resource, subprocess, sys, time\n"
    "t = time.perf_counter()\n"
    "done = subprocess.run(sys.argv[1:], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)\n"
    "wall = time.perf_counter() - t\n"
    "usage = resource.getrusage(resource.RUSAGE_CHILDREN)\n"
    "print(json.dumps({'rc': done.returncode, 'wall_s': wall, 'max_rss_kib': usage.ru_maxrss,\n"
    "                  'cpu_s': usage.ru_utime + usage.ru_stime, 'stderr': done.stderr[-2000:]}))\n"
)


def run_measured(command: Sequence[str]) -> dict:
    """Run ``command`` in a fresh child of a fresh probe process: its wall time, CPU time and peak RSS.

    The probe has no other child, so ``RUSAGE_CHILDREN`` is exactly the command's (``max_rss_kib``).
    """
    out = subprocess.run(
        [sys.executable, "-c", _PEAK_RSS_PROBE, *command], capture_output=True, text=True, check=True
    )
    result = json.loads(out.stdout)
    if result["rc"] != 0:
        raise RuntimeError(f"{' '.join(command)} failed ({result['rc']}): {result['stderr']}")
    return result


def percentiles_ms(values_ns: np.ndarray) -> dict[str, float]:
    """p50, p99 and max of nanosecond values, in milliseconds."""
    if values_ns.size == 0:
        return {"p50_ms": float("nan"), "p99_ms": float("nan"), "max_ms": float("nan")}
    p50, p99 = np.percentile(values_ns, [50, 99])
    return {"p50_ms": p50 / 1e6, "p99_ms": p99 / 1e6, "max_ms": float(values_ns.max()) / 1e6}


def cpu_model() -> str:
    """The CPU's model name (``/proc/cpuinfo``), or what :mod:`platform` says."""
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def machine() -> dict[str, object]:
    """What the figures were measured on: cores, CPU, Python, and the load when the run started."""
    return {
        "nproc": os.cpu_count(),
        "cpu": cpu_model(),
        "python": platform.python_version(),
        "load_1min": round(os.getloadavg()[0], 2),
    }


def json_main(run: Callable[[bool], dict], doc: str, quick_help: str | None = None) -> None:
    """The command line of a benchmark module: ``--quick`` (``quick_help``) goes to ``run``, whose
    figures are printed as JSON; ``doc`` is the module's docstring (its first line describes it)."""
    parser = argparse.ArgumentParser(description=doc.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help=quick_help)
    print(json.dumps(run(parser.parse_args().quick), indent=1))
