"""Progress of analyze and replay: the frame total from the MCAP summary, shown with % and ETA."""

from __future__ import annotations

import fcntl
import json
import os
import pty
import re
import struct
import subprocess
import sys
import termios
from pathlib import Path

import pytest

from daq.progress import recorded_frames

RECORDINGS = Path(__file__).resolve().parents[2] / "recordings"
RUN = RECORDINGS / "26kn-15pct-12kmh.mcap"


def test_the_total_is_the_summary_count_of_frames() -> None:
    expected = json.loads(RUN.with_suffix(".json").read_text())["frames_received"]
    assert recorded_frames(RUN) == expected
    assert recorded_frames(RUN, ["/can/none"]) == 0


def test_no_total_without_a_summary(tmp_path: Path) -> None:
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(RUN.read_bytes()[: RUN.stat().st_size // 2])  # footer and summary gone
    assert recorded_frames(cut) is None
    log = tmp_path / "run.asc"
    log.write_text("date Wed Dec 16 12:00:00.000 am 2026\nbase hex  timestamps absolute\n")
    assert recorded_frames(log) is None


def _stderr_on_a_terminal(argv: list[str]) -> str:
    """Run ``argv`` with stderr on a pseudo-terminal (so tqdm draws its bar); returns what it drew."""
    leader, follower = pty.openpty()
    fcntl.ioctl(
        follower, termios.TIOCSWINSZ, struct.pack("HHHH", 40, 120, 0, 0)
    )  # a 0-column tty draws no bar
    process = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=follower, stdin=subprocess.DEVNULL)
    os.close(follower)
    chunks = []
    while True:
        try:
            chunk = os.read(leader, 65536)
        except OSError:  # EIO: the child closed the terminal
            break
        if not chunk:
            break
        chunks.append(chunk)
    os.close(leader)
    assert process.wait(timeout=300) == 0
    return b"".join(chunks).decode(errors="replace")


@pytest.mark.slow
def test_analyze_shows_total_percentage_and_eta_on_a_terminal() -> None:
    drawn = _stderr_on_a_terminal([sys.executable, "-m", "daq", "analyze", str(RUN)])
    total = recorded_frames(RUN)
    assert re.search(r"\b\d{1,3}%\|", drawn), drawn[-500:]  # a percentage before the bar
    assert f"/{total / 1000:.1f}k" in drawn, drawn[-500:]  # the total, scaled by tqdm
    assert "<" in drawn  # tqdm's [elapsed<remaining] ETA
