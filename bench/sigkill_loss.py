"""How much of a recording a SIGKILL loses, measured the paired way.

Each pair is two ``lgp30 run --realtime --record`` processes started together. Once both have
written their first chunk and ``--after`` seconds more have passed, one gets SIGTERM and the other
SIGKILL at the same moment (which gets which alternates). The SIGTERM run closes its file with
everything it received; the killed one keeps what it had written. Both pace the same frames in real
time, so at the signals the killed run had reached the frame time the SIGTERM run spans, less the
difference of their start-up. That difference is taken from the wall time of each file's first
chunk write (the same frame time in both runs, polled every 5 ms):

    lost = span(SIGTERM file) - (start(killed) - start(SIGTERM)) - span(killed file)

with ``span`` the frame time a file holds (last frame - first frame). The figures are the median and
the maximum over the pairs.

Run: ``.venv/bin/python -m bench.sigkill_loss [--pairs 6] [--after 3]``.
"""

from __future__ import annotations

import argparse
import json
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from daq.mcapio import RecordingReader

#: the command, with the interpreter running this script (the same installation)
COMMAND = [sys.executable, "-m", "daq", "run", "--realtime", "--json", "--record"]


def _span_s(path: Path) -> float:
    """Frame time the recording spans [s]; 0 when it holds no frame."""
    with RecordingReader(path) as reader:
        t_ns = np.concatenate([np.zeros(0, np.int64), *(b.t_ns for b in reader.iter_frames())])
    return 0.0 if t_ns.size == 0 else (int(t_ns.max()) - int(t_ns.min())) / 1e9


def _first_chunk_times(
    paths: list[Path], children: list[subprocess.Popen], limit_s: float = 120
) -> list[int]:
    """Wall times [ns] at which each file was first written past its header (its first chunk)."""
    header, first = [0] * len(paths), [0] * len(paths)
    deadline = time.monotonic() + limit_s
    while not all(first) and time.monotonic() < deadline:
        now = time.time_ns()
        for i, path in enumerate(paths):
            if children[i].poll() is not None:
                raise RuntimeError(f"{path}: the run ended before its first chunk")
            size = path.stat().st_size if path.exists() else 0
            if size and not header[i]:
                header[i] = size
            elif header[i] and size > header[i] and not first[i]:
                first[i] = now
        time.sleep(0.005)
    if not all(first):
        raise RuntimeError(f"no first chunk within {limit_s} s")
    return first


def pair(folder: Path, k: int, after_s: float) -> float:
    """One pair: seconds of frame time the SIGKILL run lost against the SIGTERM run."""
    paths = [folder / f"pair{k}-a.mcap", folder / f"pair{k}-b.mcap"]
    children = [
        subprocess.Popen([*COMMAND, str(p)], stdout=subprocess.PIPE, stderr=subprocess.PIPE) for p in paths
    ]
    try:
        started = _first_chunk_times(paths, children)
        time.sleep(after_s)
        killed, stopped = (0, 1) if k % 2 else (1, 0)
        children[killed].send_signal(signal.SIGKILL)
        children[stopped].send_signal(signal.SIGTERM)
        for child in children:
            child.communicate(timeout=60)
    finally:
        for child in children:
            if child.poll() is None:
                child.kill()
    offset_s = (started[killed] - started[stopped]) / 1e9
    return _span_s(paths[stopped]) - offset_s - _span_s(paths[killed])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pairs", type=int, default=6, help="pairs of runs (default 6)")
    parser.add_argument("--after", type=float, default=3.0, help="seconds of recording before the signals")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="lgp30-sigkill-") as folder:
        lost = [pair(Path(folder), k, args.after) for k in range(args.pairs)]
    print(
        json.dumps(
            {
                "pairs": args.pairs,
                "lost_s": [round(x, 3) for x in lost],
                "lost_median_s": round(float(np.median(lost)), 3),
                "lost_max_s": round(max(lost), 3),
            }
        )
    )


if __name__ == "__main__":
    main()
