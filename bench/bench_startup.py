"""Bench P6: start-up of the ``lgp30`` command, per subcommand, in CPU time.

Each figure is the CPU time (user + system, ``resource.getrusage`` of the children) of a fresh
``python -m daq ...`` process, the median of :data:`REPEATS`: ``--version``, ``--help``, and
``<subcommand> --help`` for every subcommand (its module imported and its parser built). Beside
them, in the same run: Python's own start-up (``python -c pass``) and the eager path the command
line used before discovery was lazy (every subcommand imported and every parser built:
``daq.cli.build_parser()``). And ``run --help`` as installed without the ``[mdf]`` extra: python-can
imports asammdf at ``import can`` whenever it is installed.

Run: ``.venv/bin/python -m bench.bench_startup [--quick]``.
"""

from __future__ import annotations

import sys

import numpy as np

from bench.measure import json_main, run_measured
from daq.cli import _subcommands

REPEATS = 5
#: ``lgp30`` as installed without the ``[mdf]`` extra (python-can then finds no asammdf to import)
WITHOUT_MDF = (
    "import sys; sys.modules['asammdf'] = None; from daq.cli import main; sys.exit(main(sys.argv[1:]))"
)


def _cpu_s(command: list[str], repeats: int) -> float:
    return float(np.median([run_measured(command)["cpu_s"] for _ in range(repeats)]))


def run(quick: bool = False) -> dict:
    repeats = 2 if quick else REPEATS
    python = [sys.executable]
    commands = {
        "python": [*python, "-c", "pass"],
        "eager": [*python, "-c", "import daq.cli; daq.cli.build_parser()"],
        "--version": [*python, "-m", "daq", "--version"],
        "--help": [*python, "-m", "daq", "--help"],
    }
    commands |= {c.NAME: [*python, "-m", "daq", c.NAME, "--help"] for c in _subcommands()}
    commands["run without [mdf]"] = [*python, "-c", WITHOUT_MDF, "run", "--help"]
    return {"repeats": repeats, "cpu_s": {name: _cpu_s(cmd, repeats) for name, cmd in commands.items()}}


def main() -> None:
    json_main(run, __doc__)


if __name__ == "__main__":
    main()
