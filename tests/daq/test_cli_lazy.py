"""The command line finds its subcommands by file name and imports only the one that runs."""

from __future__ import annotations

import importlib
import json
import subprocess
import sys
from pathlib import Path

import pytest

import daq.cli

ROOT = Path(__file__).resolve().parents[2]
PROBE = """
import json, sys
from daq.cli import main
try:
    status = main({argv!r})
except SystemExit as exit:
    status = exit.code
heavy = sorted(m for m in sys.modules if m.startswith("daq.cli.") or m in ("numpy", "cantools", "can"))
print(json.dumps(heavy))
"""


def imported_by(argv: list[str]) -> list[str]:
    done = subprocess.run(
        [sys.executable, "-c", PROBE.format(argv=argv)], capture_output=True, text=True, cwd=ROOT, timeout=60
    )
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.splitlines()[-1])


def test_every_subcommand_file_is_found_with_its_name_and_help() -> None:
    files = sorted(p.stem for p in Path(daq.cli.__file__).parent.glob("[!_]*.py"))
    found = daq.cli._subcommands()
    assert [c.NAME for c in found] == files
    for command in found:
        module = importlib.import_module(f"daq.cli.{command.NAME}")
        assert (module.NAME, module.HELP) == (command.NAME, command.HELP)


@pytest.mark.parametrize("argv", [["--version"], ["--help"]])
def test_version_and_help_import_no_subcommand(argv: list[str]) -> None:
    assert imported_by(argv) == []


def test_a_subcommand_imports_itself_only() -> None:
    assert [m for m in imported_by(["dbc", "--help"]) if m.startswith("daq.cli.")] == ["daq.cli.dbc"]
