"""The README's commands, extracted from its code blocks: those that can run here are run as written.

Every command line of the README's code blocks must match one rule below: either it is run (with
the README's ``ENV/bin/lgp30`` and ``ENV/bin/python`` taken as this interpreter, wherever the package
is installed, in a scratch directory that sees the shipped ``recordings/``), or the rule says where it
is checked instead. ENV is the folder the README's own install command creates. A new README
command without a rule fails the test, so none goes unchecked silently.
"""

from __future__ import annotations

import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
README = ROOT / "README.md"
#: the environment folder the README's install command creates (``python3 -m venv ENV``)
ENV = re.search(r"^python3 -m venv (\S+) ", README.read_text(), re.MULTILINE)[1]
BIN = re.escape(f"{ENV}/bin/")
COMMAND_START = re.compile(rf"^({BIN}|python3 |lgp30 |sudo |candump|cansend|canplayer|source )")

#: (pattern, None to run it here | the reason and the place it is checked instead)
RULES: list[tuple[str, str | None]] = [
    (rf"^python3 -m venv {re.escape(ENV)} && ", "the install from a fresh clone: .ci/run does exactly this"),
    (rf"^{BIN}lgp30 view \S+\.mcap --save \S+\.rrd$", None),
    (rf"^{BIN}lgp30 analyze \S+\.mcap --plot \S+\.png$", None),
    (rf"^{BIN}lgp30 view \S+\.mcap --serve$", "serves until Ctrl-C: tests/dashboard/test_browser.py"),
    (rf"^{BIN}lgp30 view \S+\.mcap$", "opens a native viewer window: needs a display"),
    (rf"^{BIN}python -m can\.player -i virtual -c lgp30 \S+\.mcap$", None),
    (
        r"^lgp30 campaign ",
        "minutes of runs: tests/campaign/test_cli_campaign.py runs small campaigns, bench P7 this matrix",
    ),
    (
        r"-i socketcan|^sudo |^candump|^cansend|^canplayer",
        "needs SocketCAN vcan0: tests/hil under vcanvm in .ci/run",
    ),
]


def readme_commands() -> list[str]:
    """Command lines of the README's code blocks, comments stripped."""
    commands, inside = [], False
    for line in README.read_text().splitlines():
        if line.startswith("```"):
            inside = not inside
            continue
        if inside and COMMAND_START.match(line):
            commands.append(re.sub(r"\s+#\s.*$", "", line).strip())
    return commands


def rule_of(command: str) -> tuple[str, str | None]:
    matches = [(p, why) for p, why in RULES if re.search(p, command)]
    assert matches, f"README command without a rule in {__file__}: {command!r}"
    return matches[0]


def _argv(command: str) -> list[str]:
    words = shlex.split(command)
    head = {f"{ENV}/bin/lgp30": [sys.executable, "-m", "daq"], f"{ENV}/bin/python": [sys.executable]}
    return [*head[words[0]], *words[1:]]


def test_every_readme_command_is_run_or_checked_elsewhere() -> None:
    commands = readme_commands()
    assert len(commands) > 10
    for command in commands:
        rule_of(command)


RUNNABLE = sorted({c for c in readme_commands() if rule_of(c)[1] is None})


@pytest.fixture
def scratch(tmp_path: Path) -> Path:
    (tmp_path / "recordings").symlink_to(ROOT / "recordings")
    return tmp_path


@pytest.mark.slow
@pytest.mark.parametrize("command", RUNNABLE)
def test_readme_command_runs_as_written(command: str, scratch: Path) -> None:
    argv = _argv(command)
    if "can.player" in command:  # plays 66 s in real time: it must start playing without an error
        process = subprocess.Popen(
            argv, cwd=scratch, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
        )
        try:
            process.wait(timeout=8)
        except subprocess.TimeoutExpired:
            process.terminate()
        out, err = process.communicate(timeout=30)
        assert "Traceback" not in err and "error" not in err.lower(), err
        assert "Can LogReader" in out, out
        return
    done = subprocess.run(argv, cwd=scratch, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    for word in shlex.split(command):
        if word.endswith((".png", ".rrd")):
            assert (scratch / word).stat().st_size > 0, word
