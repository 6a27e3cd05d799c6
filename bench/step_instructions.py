"""Instructions a fast-mode rig step executes (valgrind's callgrind), against another build's in turns.

This machine's wall clock moves by up to 1.5 times between processes minutes apart, more than a
change to the step is worth; the number of instructions a step executes does not move with it. The
rig of bench P3 (its scenario, onto a hand-over bus, no truth callback) runs ``WARM_UP_STEPS`` and
then ``--steps`` steps in a child process under ``valgrind --tool=callgrind``, counting only inside
``Rig.run_to_end`` (its compiled C function; in a pure-Python build nothing is counted and the
command says so). With ``--baseline DIR`` (a checkout of another commit, its extensions built in
place: ``python setup.py build_ext --inplace``) the same work runs from that tree at the same time,
one child on each core, and the ratio is printed.

Run: ``.venv/bin/python -m bench.step_instructions [--steps N] [--baseline DIR]`` (needs valgrind,
``apt-get install -y valgrind``; about 1.5 minutes). Not part of ``python -m bench``.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

#: steps run before the counted ones start mattering (the first steps build the meter's state)
WARM_UP_STEPS = 2_000
#: the compiled function whose instructions are counted (mypyc's name for ``Rig.run_to_end``)
COUNTED_FUNCTION = "CPyDef_rig___Rig___run_to_end"

#: the child's work: the rig of bench P3 for WARM_UP_STEPS + argv[1] steps
WORK = """
import sys
from bench.bench_emulator import SCENARIO
from bridge.handover import HandOverBus
from bridge.publisher import Publisher
from bridge.rig import Rig
from model.scenario import load_scenario
bus = HandOverBus("instructions")
rig = Rig(load_scenario(SCENARIO), Publisher(bus, realtime=False))
steps = rig.run_to_end(max_steps={warm_up}) + rig.run_to_end(max_steps=int(sys.argv[1]))
bus.take()
bus.shutdown()
print(steps)
"""


def instructions(tree: Path | None, steps: int) -> dict:
    """Instructions a step inside Rig.run_to_end, run from ``tree`` (None: this install)."""
    env = dict(os.environ)
    if tree is not None:
        env["PYTHONPATH"] = str(tree)
    done = subprocess.run(
        [
            "valgrind",
            "--tool=callgrind",
            "--callgrind-out-file=/dev/null",
            "--collect-atstart=no",
            f"--toggle-collect={COUNTED_FUNCTION}",
            sys.executable,
            "-c",
            WORK.format(warm_up=WARM_UP_STEPS),
            str(steps),
        ],
        capture_output=True,
        text=True,
        env=env,
        cwd=Path(__file__).resolve().parents[1] if tree is None else tree,
        check=False,
    )
    collected = re.search(r"Collected : (\d+)", done.stderr)
    if done.returncode != 0 or collected is None:
        last = (done.stderr.strip().splitlines() or ["no output"])[-1]
        raise SystemExit(f"step_instructions: the run from {tree or 'this install'} failed: {last}")
    stepped = int(done.stdout.split()[-1])
    counted = int(collected.group(1))
    if counted == 0:
        raise SystemExit(f"step_instructions: {tree or 'this install'} runs the rig as pure Python")
    return {"tree": str(tree or "this install"), "steps": stepped, "per_step": counted / stepped}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20_000, help="steps counted after the warm-up")
    parser.add_argument("--baseline", type=Path, metavar="DIR", help="a built checkout to compare with")
    args = parser.parse_args()
    if args.steps < 1:
        parser.error(f"--steps: must be >= 1, got {args.steps}")
    if args.baseline is not None and not (args.baseline / "bridge" / "rig.py").is_file():
        parser.error(f"--baseline: {str(args.baseline)!r} is not a checkout of lgp30-daq")
    if shutil.which("valgrind") is None:
        raise SystemExit("step_instructions: valgrind is not installed (apt-get install -y valgrind)")
    trees = [None] if args.baseline is None else [None, args.baseline.resolve()]
    with ThreadPoolExecutor(len(trees)) as pool:  # one child on each core
        results = list(pool.map(lambda tree: instructions(tree, args.steps), trees))
    out: dict = {"this": results[0]}
    if len(results) > 1:
        out["baseline"] = results[1]
        out["ratio"] = results[1]["per_step"] / results[0]["per_step"]
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
