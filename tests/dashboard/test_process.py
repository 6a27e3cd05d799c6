"""The dashboard in its own process: what it writes, its merged calls, its errors and its ends."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import textwrap
import time
from multiprocessing.connection import Connection
from pathlib import Path

import numpy as np
import pyarrow as pa
import pytest

from daq.dashboard import Dashboard, DashboardError
from daq.dashboard.layout import WINDOW_SERIES
from daq.dashboard.process import DashboardProcess, _merged_calls
from daq.dashboard.viewer import rerun_executable
from daq.records import BusStatistics, WindowBatch
from model.errors import ParameterError

from .test_save import read_recording


def _feed(dashboard: Dashboard | DashboardProcess, make_windows) -> None:
    dashboard.log_model_curve(np.linspace(0, 1, 5), np.linspace(0, 9e3, 5))
    dashboard.log_windows(make_windows(10, invalid=[3], verdicts=["mobile"] * 5 + ["at_risk"] * 5))
    dashboard.log_windows(make_windows(10, t0_ns=1_000_000_000, verdicts=["immobile"] * 10))
    dashboard.log_signal("/signals/bridge_counts", np.arange(100) * 1_000_000, np.arange(100))
    dashboard.log_bus_stats(2_000_000_000, BusStatistics(received=2400, decoded=2390), bus_load=0.31)
    dashboard.log_event(500_000_000, "operator: stump at 12 m", "WARN")


def _without_log_times(tables: dict[str, pa.Table]) -> dict[str, pa.Table]:
    """The tables without the SDK's own ``log_time``/``log_tick`` timelines (when it was logged)."""
    return {e: t.select([n for n in t.column_names if not n.startswith("log_")]) for e, t in tables.items()}


def test_the_child_writes_what_the_dashboard_writes_in_this_process(tmp_path: Path, make_windows) -> None:
    here, there = tmp_path / "here.rrd", tmp_path / "there.rrd"
    with Dashboard("save", here) as dashboard:
        _feed(dashboard, make_windows)
    child = DashboardProcess("save", there)
    _feed(child, make_windows)
    child.close()
    tables = _without_log_times(read_recording(there))
    assert set(tables) == set(_without_log_times(read_recording(here)))
    for series in WINDOW_SERIES:
        assert tables[series.entity].num_rows == 20, series.entity
    for entity, table in _without_log_times(read_recording(here)).items():
        if entity == "/readout":  # merged calls (a child behind) show one read-out, of the last window
            assert tables[entity].num_rows <= table.num_rows
            assert tables[entity].slice(tables[entity].num_rows - 1).equals(table.slice(table.num_rows - 1))
        else:
            assert tables[entity].equals(table), entity
    verify = subprocess.run([rerun_executable(), "rrd", "verify", str(there)], capture_output=True, text=True)
    assert verify.returncode == 0, verify.stderr


def test_waiting_window_calls_are_merged_and_nothing_else(make_windows) -> None:
    ours, theirs = socket.socketpair()
    sender, receiver = Connection(ours.detach()), Connection(theirs.detach())
    first, second, third = make_windows(2), make_windows(3, t0_ns=10**9), make_windows(1, t0_ns=2 * 10**9)
    for call in (
        ("log_windows", (first,), {}),
        ("log_windows", (second,), {}),
        ("log_event", (0, "note"), {"level": "INFO"}),
        ("log_windows", (third,), {}),
    ):
        sender.send(call)
    sender.close()
    calls = list(_merged_calls(receiver))
    assert [(name, count) for name, _, _, count in calls] == [
        ("log_windows", 2),
        ("log_event", 1),
        ("log_windows", 1),
    ]
    merged = calls[0][1][0]
    assert isinstance(merged, WindowBatch)
    np.testing.assert_array_equal(merged.t_ns, np.concatenate([first.t_ns, second.t_ns]))
    assert calls[1][1:3] == ((0, "note"), {"level": "INFO"})


def test_window_calls_are_stamped_when_the_child_has_done_them(tmp_path: Path, make_windows) -> None:
    before = time.perf_counter_ns()
    child = DashboardProcess("save", tmp_path / "run.rrd")
    child.log_windows(make_windows(2))  # before time_windows: not stamped
    child.time_windows()
    for k in range(5):
        child.log_windows(make_windows(2, t0_ns=(k + 1) * 10**9))
    child.close()
    stamps = child.windows_shown_ns
    assert stamps is not None and len(stamps) == 5
    assert before < stamps[0] and np.all(np.diff(stamps) >= 0) and stamps[-1] < time.perf_counter_ns()


def test_errors_in_making_it_are_the_dashboards_own(tmp_path: Path) -> None:
    with pytest.raises(DashboardError, match="cannot write") as info:
        DashboardProcess("save", tmp_path / "missing" / "run.rrd")
    assert "\n" not in str(info.value)
    with pytest.raises(ParameterError, match="--rerun-window"):
        DashboardProcess("save", tmp_path / "run.rrd", window_s=-1.0)


def test_a_child_that_died_is_one_error_at_close_and_no_call_raises(tmp_path: Path, make_windows) -> None:
    child = DashboardProcess("save", tmp_path / "run.rrd")
    child._process.kill()
    child._process.wait()
    for _ in range(50):  # more than a socket buffer's worth: the calls after its death are dropped
        child.log_windows(make_windows(10))
    with pytest.raises(DashboardError, match=r"the dashboard process ended \(exit status -9\)"):
        child.close()
    child.close()  # idempotent


def test_a_failed_call_in_the_child_is_reported_at_close(tmp_path: Path) -> None:
    child = DashboardProcess("save", tmp_path / "run.rrd")
    child.log_signal("/signals/x", np.arange(3), np.zeros(2))
    child.log_event(0, "after the failure")
    with pytest.raises(DashboardError, match=r"--rerun save: .*shapes \(3,\) and \(2,\)"):
        child.close()


def test_the_child_ignores_ctrl_c_and_sigterm(tmp_path: Path, make_windows) -> None:
    """The logger handles both and then closes the dashboard; the child must live until then."""
    path = tmp_path / "run.rrd"
    child = DashboardProcess("save", path)
    child.log_windows(make_windows(5))
    for signum in (signal.SIGINT, signal.SIGTERM):
        child._process.send_signal(signum)
    child.log_windows(make_windows(5, t0_ns=10**9))
    child.close()
    assert child._process.returncode == 0
    assert read_recording(path)[WINDOW_SERIES[0].entity].num_rows == 10


def test_a_killed_logger_leaves_a_finished_file(tmp_path: Path) -> None:
    """The logger dies (SIGKILL); its child sees the socket close and still finishes the .rrd."""
    path = tmp_path / "run.rrd"
    script = textwrap.dedent(
        f"""
        import os, signal, sys
        sys.path.insert(0, {str(Path(__file__).parent)!r})
        from conftest import build_windows
        from daq.dashboard.process import DashboardProcess
        child = DashboardProcess("save", {str(path)!r})
        child.log_windows(build_windows(7))
        print(child._process.pid, flush=True)
        os.kill(os.getpid(), signal.SIGKILL)
        """
    )
    logger = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    assert logger.returncode == -signal.SIGKILL, logger.stderr
    pid = int(logger.stdout)
    deadline = time.monotonic() + 60
    while _running(pid) and time.monotonic() < deadline:  # a readiness check
        time.sleep(0.05)
    assert not _running(pid), "the dashboard process outlived its logger by a minute"
    verify = subprocess.run([rerun_executable(), "rrd", "verify", str(path)], capture_output=True, text=True)
    assert verify.returncode == 0, verify.stderr
    assert read_recording(path)[WINDOW_SERIES[0].entity].num_rows == 7


def _running(pid: int) -> bool:
    """Whether ``pid`` runs (not gone, not a zombie waiting for its new parent to reap it)."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except FileNotFoundError:
        return False
    return stat.rpartition(")")[2].split()[0] != "Z"


def test_the_child_sees_this_processs_environment_as_it_is_now(tmp_path: Path, monkeypatch) -> None:
    """A fresh interpreter, not a fork of an older one: ``--rerun spawn`` looks for the display."""
    for var in ("DISPLAY", "WAYLAND_DISPLAY", "WAYLAND_SOCKET"):
        monkeypatch.delenv(var, raising=False)
    with pytest.raises(DashboardError, match="no display"):
        DashboardProcess("spawn")
    assert os.environ.get("DISPLAY") is None
