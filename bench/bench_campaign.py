"""Bench P7: ``lgp30 campaign --matrix papers --seeds 10`` on this machine, all cores.

The campaign runs in a fresh directory as a user runs it (``python -m daq campaign ... --json``);
figures: its wall time, the runs, the workers, and the sum of the runs' own wall and CPU times
(what one core would take), so the speed-up from the workers is measured in the same run.
``--quick`` runs one seed per scenario.

Run: ``.venv/bin/python -m bench.bench_campaign [--quick]``.
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from bench.measure import json_main

SEEDS = 10


def run(quick: bool = False) -> dict:
    seeds = 1 if quick else SEEDS
    with tempfile.TemporaryDirectory(prefix="lgp30-bench-campaign-") as tmp:
        out = Path(tmp) / "campaign"
        argv = ["campaign", "--matrix", "papers", "--seeds", str(seeds), "--out", str(out), "--json"]
        started = time.perf_counter()
        done = subprocess.run(
            [sys.executable, "-m", "daq", *argv],
            capture_output=True,
            text=True,
        )
        wall = time.perf_counter() - started
        if done.returncode != 0:
            raise RuntimeError(f"lgp30 campaign failed ({done.returncode}): {done.stderr[-2000:]}")
        result = json.loads(done.stdout)
        runs = [json.loads(p.read_text()) for p in (out / "runs").glob("*.json")]
    return {
        "seeds": seeds,
        "runs": len(runs),
        "workers": result["campaign"]["workers"],
        "wall_s": wall,
        "runs_wall_sum_s": sum(r["wall_s"] for r in runs),
        "runs_cpu_sum_s": sum(r["cpu_s"] for r in runs),
        "run_wall_median_s": sorted(r["wall_s"] for r in runs)[len(runs) // 2],
    }


def main() -> None:
    json_main(run, __doc__)


if __name__ == "__main__":
    main()
