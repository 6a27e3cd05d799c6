"""``lgp30 campaign --dask``: the same campaign on a Dask distributed LocalCluster, the same table."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import distributed  # the 'dask' extra, part of the 'test' extra
import pytest

from daq.cli import main

ROOT = Path(__file__).resolve().parents[2]
ARGV = ["campaign", "--scenarios", "26kn-15pct-12kmh", "26kn-15pct-6kmh", "--seeds", "2", "--distance", "5"]


def test_a_dask_campaign_gives_the_table_of_a_local_one(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    local = subprocess.run(
        [sys.executable, "-m", "daq", *ARGV, "--out", str(tmp_path / "local"), "--json"],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=300,
    )
    assert local.returncode == 0, local.stderr
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=2, processes=False, dashboard_address=None
    ) as cluster:
        status = main([*ARGV, "--out", str(tmp_path / "dask"), "--dask", cluster.scheduler_address, "--json"])
    assert status == 0
    on_dask = json.loads(capsys.readouterr().out)
    assert on_dask["campaign"]["executor"] == "dask" and on_dask["campaign"]["runs_run"] == 4
    assert on_dask["scenarios"] == json.loads(local.stdout)["scenarios"]
    assert on_dask["comparisons"] == json.loads(local.stdout)["comparisons"]


def test_an_unreachable_scheduler_is_one_line(tmp_path: Path) -> None:
    done = subprocess.run(
        [sys.executable, "-m", "daq", *ARGV, "--out", str(tmp_path), "--dask", "tcp://127.0.0.1:9"],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=120,
    )
    assert done.returncode == 2
    assert done.stderr.strip().splitlines()[-1].startswith("lgp30 campaign: error: --dask: cannot reach")
