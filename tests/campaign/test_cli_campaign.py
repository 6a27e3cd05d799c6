"""``lgp30 campaign`` as a user runs it: same numbers as ``lgp30 run``, resume, failures, outputs."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import pyarrow.parquet as pq
import pytest

ROOT = Path(__file__).resolve().parents[2]
#: a short path keeps each run well under a second of CPU
DISTANCE = ["--distance", "5"]


def lgp30(*argv: str, cwd: Path = ROOT) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "daq", *argv], capture_output=True, text=True, cwd=cwd, timeout=300
    )


def one_worker(seeds: int) -> list[str]:
    """The arguments of a campaign of ``seeds`` runs of one scenario, one after the other."""
    return ["campaign", "--scenarios", "26kn-15pct-12kmh", "--seeds", str(seeds), "--workers", "1", *DISTANCE]


def start(argv: list[str], out: Path) -> subprocess.Popen:
    """``lgp30 *argv --out out`` in the background."""
    return subprocess.Popen(
        [sys.executable, "-m", "daq", *argv, "--out", str(out)],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def wait_until(child: subprocess.Popen, ready: Callable[[], bool]) -> None:
    """Return once ``ready()`` holds; fail with the child's output if it ends first or 120 s pass."""
    deadline = time.monotonic() + 120
    while not ready():
        assert child.poll() is None and time.monotonic() < deadline, child.communicate()
        time.sleep(0.02)


def test_a_campaign_run_has_the_summary_of_lgp30_run(tmp_path: Path) -> None:
    out = tmp_path / "c"
    done = lgp30(
        "campaign",
        "--scenarios",
        "26kn-15pct-6kmh",
        "--seed-list",
        "7",
        *DISTANCE,
        "--out",
        str(out),
        "--json",
    )
    assert done.returncode == 0, done.stderr
    single = lgp30("run", "--scenario", "26kn-15pct-6kmh", "--seed", "7", *DISTANCE, "--json", "--no-record")
    assert single.returncode == 0, single.stderr
    stored = json.loads((out / "runs" / "26kn-15pct-6kmh-seed7.json").read_text())
    assert stored["summary"] == json.loads(single.stdout)
    (row,) = json.loads(done.stdout)["scenarios"]
    assert row["force_kn_mean"] == stored["summary"]["tractive_force_kn_mean"]


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_an_interrupted_campaign_resumes_with_the_rest(tmp_path: Path, signum: int) -> None:
    out, argv = tmp_path / "c", one_worker(5)
    runs = out / "runs"
    child = start(argv, out)
    wait_until(child, lambda: len(list(runs.glob("*.json"))) >= 2)  # readiness: two runs stored
    child.send_signal(signum)
    _, err = child.communicate(timeout=60)
    assert child.returncode == 130, err
    assert "the same command resumes" in err and "Traceback" not in err
    stored = {p.name: p.stat().st_mtime_ns for p in runs.glob("*.json")}
    assert 2 <= len(stored) < 5
    assert not list(runs.glob(".*.tmp"))  # no half-written run left behind

    again = lgp30(*argv, "--out", str(out), "--json")
    assert again.returncode == 0, again.stderr
    report = json.loads(again.stdout)["campaign"]
    assert report["runs_stored_before"] == len(stored)
    assert report["runs_run"] == 5 - len(stored)
    assert {p.name: p.stat().st_mtime_ns for p in runs.glob("*.json") if p.name in stored} == stored
    assert len(list(runs.glob("*.json"))) == 5


def test_a_failed_run_is_reported_and_the_rest_is_tabled(tmp_path: Path) -> None:
    broken = tmp_path / "broken.toml"
    broken.write_text(
        'name = "broken"\nbase = "26kn-15pct-12kmh"\n'
        '[[faults]]\ntarget = "torque"\nfault = "no_such_fault"\nstart_s = 1.0\nend_s = 2.0\n'
    )
    out = tmp_path / "c"
    done = lgp30(
        "campaign",
        "--scenarios",
        "26kn-0pct-12kmh",
        str(broken),
        *DISTANCE,
        "--out",
        str(out),
        "--record",
        "--json",
    )
    assert done.returncode == 1
    result = json.loads(done.stdout)
    (failure,) = result["failures"]
    assert failure["run"] == "broken-seed2009" and "no_such_fault" in failure["error"]
    assert [r["scenario"] for r in result["scenarios"]] == ["26kn-0pct-12kmh"]
    assert "failed: no_such_fault" not in done.stderr and "Traceback" not in done.stderr
    assert pq.read_table(out / "campaign.parquet").to_pylist() == result["scenarios"]
    csv_lines = (out / "campaign.csv").read_text().splitlines()
    assert len(csv_lines) == 2 and csv_lines[1].startswith("26kn-0pct-12kmh,26.0,0.0,12.0,undrained,1,0,")
    stored = json.loads((out / "runs" / "26kn-0pct-12kmh-seed2009.json").read_text())
    recording = out / "recordings" / "26kn-0pct-12kmh-seed2009.mcap"
    assert stored["summary"]["recording"] == str(recording.resolve()) and recording.stat().st_size > 0
    for png in ("force-deflation.png", "force-speed.png"):
        assert (out / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_directory_that_is_not_a_campaigns_is_refused_unless_forced(tmp_path: Path) -> None:
    (tmp_path / "notes.txt").write_text("mine")
    argv = ["campaign", "--scenarios", "26kn-15pct-12kmh", *DISTANCE, "--out", str(tmp_path)]
    refused = lgp30(*argv)
    assert refused.returncode == 2
    assert refused.stderr.strip().splitlines() == [
        f"lgp30 campaign: error: --out: {tmp_path} is not a campaign directory (it holds 'notes.txt'); "
        "choose another or add --force"
    ]
    assert lgp30(*argv, "--force").returncode == 0
    assert (tmp_path / "notes.txt").read_text() == "mine"
    other = lgp30("campaign", "--scenarios", "26kn-15pct-12kmh", "--distance", "6", "--out", str(tmp_path))
    assert other.returncode == 2 and "other settings" in other.stderr


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--scenarios", "no-such-scenario"], "no-such-scenario"),
        (["--seeds", "0"], "--seeds: must be at least 1, got 0"),
        (["--workers", "0"], "--workers: must be at least 1, got 0"),
    ],
)
def test_bad_input_is_one_line(tmp_path: Path, argv: list[str], message: str) -> None:
    done = lgp30("campaign", *DISTANCE, "--out", str(tmp_path / "c"), *argv)
    assert done.returncode == 2
    (line,) = done.stderr.strip().splitlines()[-1:]
    assert line.startswith("lgp30 campaign: error:") and message in line


def test_a_killed_worker_ends_the_campaign_on_one_line_and_it_resumes(tmp_path: Path) -> None:
    out, argv = tmp_path / "c", one_worker(3)
    child = start(argv, out)
    children = Path(f"/proc/{child.pid}/task/{child.pid}/children")
    wait_until(child, lambda: (out / "runs").is_dir() and bool(children.read_text().split()))  # the worker
    worker = int(children.read_text().split()[0])
    os.kill(worker, signal.SIGKILL)
    _, err = child.communicate(timeout=60)
    assert child.returncode == 1
    assert err.strip().splitlines()[-1] == (
        "lgp30 campaign: error: a worker process died (killed, or out of memory); "
        "the runs stored so far are kept and the same command resumes"
    )
    assert "Traceback" not in err
    again = lgp30(*argv, "--out", str(out), "--json")
    assert again.returncode == 0, again.stderr
    assert len(list((out / "runs").glob("*.json"))) == 3
