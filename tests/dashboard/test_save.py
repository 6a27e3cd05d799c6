"""Save mode: the .rrd verifies and holds the expected entities, rows, times and gaps.

Spawn mode streams the same data to a viewer: checked here with a headless stand-in for the native
viewer window (no display on CI machines).
"""

from __future__ import annotations

import signal
import socket
import subprocess
import time
from collections import defaultdict
from pathlib import Path

import numpy as np
import pyarrow as pa
import pytest
import rerun as rr

from daq.dashboard import Dashboard
from daq.dashboard.layout import WINDOW_SERIES
from daq.dashboard.viewer import rerun_executable
from daq.records import FAULT_BITS, BusStatistics


def read_recording(path: Path) -> dict[str, pa.Table]:
    """The temporal rows of each entity of the recording in ``path``, sorted by sim_time."""
    batches: dict[str, list[pa.RecordBatch]] = defaultdict(list)
    for chunk in rr.chunk.RrdReader(path).stream():
        if not chunk.is_static:
            batches[chunk.entity_path].append(chunk.to_record_batch())
    tables = {}
    for entity, parts in batches.items():
        names = [n for n in parts[0].schema.names if n != "rerun.controls.RowId"]
        table = pa.concat_tables([pa.Table.from_batches([b]).select(names) for b in parts])
        tables[entity] = table.sort_by("sim_time")
    return tables


def column_named(table: pa.Table, suffix: str) -> list:
    (name,) = [n for n in table.column_names if n.endswith(suffix)]
    return table.column(name).to_pylist()


@pytest.fixture
def recording(tmp_path: Path, make_windows) -> tuple[Path, dict[str, pa.Table]]:
    path = tmp_path / "run.rrd"
    first = make_windows(
        10, invalid=[3], verdicts=["mobile"] * 5 + ["at_risk"] * 5, faults={7: "radar_invalid"}
    )
    second = make_windows(10, t0_ns=1_000_000_000, verdicts=["at_risk"] * 8 + ["immobile"] * 2)
    with Dashboard("save", path, recording_name="test run") as dashboard:
        dashboard.log_windows(first)
        dashboard.log_windows(second)
        dashboard.log_signal("/signals/hub_torque", np.arange(1000) * 1_000_000, np.linspace(0.0, 1.0, 1000))
        dashboard.log_bus_stats(0, BusStatistics(received=0, decoded=0))
        dashboard.log_bus_stats(2_000_000_000, BusStatistics(received=2400, decoded=2390), bus_load=0.31)
        dashboard.log_event(500_000_000, "operator: stump at 12 m", "warn")
    return path, read_recording(path)


def test_rrd_verify_passes(recording) -> None:
    path, _ = recording
    result = subprocess.run(
        [rerun_executable(), "rrd", "verify", str(path)], capture_output=True, text=True, timeout=60
    )
    assert result.returncode == 0, result.stderr
    assert "verified without error" in result.stdout + result.stderr


def test_every_window_series_has_one_row_per_window(recording) -> None:
    _, tables = recording
    for series in WINDOW_SERIES:
        assert tables[series.entity].num_rows == 20, series.entity
    for limit in (
        "/slip/limit",
        "/sinkage/critical_100mm",
        "/sinkage/critical_120mm",
        "/sinkage/ground_clearance",
    ):
        assert tables[limit].num_rows == 20, limit
    assert tables["/signals/hub_torque"].num_rows == 1000


def test_times_and_distance_come_from_the_windows(recording, make_windows) -> None:
    _, tables = recording
    radar = tables["/vehicle/speed/radar"]
    expected_t = np.concatenate([np.arange(10), 10 + np.arange(10)]) * 100_000_000
    sim_time = radar.column("sim_time").cast(pa.int64()).to_numpy()
    np.testing.assert_array_equal(sim_time, expected_t)
    first = make_windows(10)
    np.testing.assert_array_equal(
        radar.column("distance_mm").to_numpy()[:10], np.round(first.distance_m * 1000).astype(np.int64)
    )


def test_invalid_windows_are_gaps_not_zeros(recording) -> None:
    _, tables = recording
    slip = column_named(tables["/slip"], "scalars")
    force = column_named(tables["/traction/measured"], "scalars")
    assert slip[3] == [] and force[3] == []
    assert slip[2] == [pytest.approx(20.0)]  # % (the window's slip is 0.20)
    assert force[4] == [pytest.approx(9.0)]  # kN (9000 N)
    assert sum(1 for row in force if row == []) == 1


def test_verdict_is_logged_where_it_changes(recording) -> None:
    _, tables = recording
    verdict = tables["/verdict"]
    assert column_named(verdict, "state") == [["mobile"], ["at_risk"], ["immobile"]]
    assert verdict.column("sim_time").cast(pa.int64()).to_pylist() == [0, 500_000_000, 1_800_000_000]


def test_fault_lane_shows_onset_and_clear(recording) -> None:
    _, tables = recording
    radar = tables["/faults/radar_invalid"]
    assert column_named(radar, "state") == [[""], ["active"], [""]]
    assert set(FAULT_BITS) <= {e.rsplit("/", 1)[-1] for e in tables if e.startswith("/faults/")}


def test_events_hold_changes_and_the_logged_note(recording) -> None:
    _, tables = recording
    events = tables["/events"]
    texts = [row[0] if isinstance(row, list) else row for row in column_named(events, "text")]
    assert "operator: stump at 12 m" in texts
    assert "verdict: immobile" in texts
    assert "fault radar_invalid active" in texts and "fault radar_invalid cleared" in texts


def test_bus_rates_are_differences_over_time(recording) -> None:
    _, tables = recording
    (rates,) = column_named(tables["/bus/rate"], "scalars")
    assert rates[:2] == [pytest.approx(1200.0), pytest.approx(1195.0)]
    assert column_named(tables["/bus/load"], "scalars") == [[pytest.approx(0.31)]]


def test_the_file_carries_the_dashboard_layout(recording) -> None:
    path, _ = recording
    reader = rr.chunk.RrdReader(path)
    assert len(reader.recordings()) == 1 and reader.recordings()[0].application_id == "lgp30"
    assert len(reader.blueprints()) == 1


def _listening(port: int, timeout_s: float = 30.0) -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        try:
            socket.create_connection(("127.0.0.1", port), timeout=0.2).close()
            return
        except OSError:
            time.sleep(0.05)
    pytest.fail(f"nothing listens on port {port} after {timeout_s} s")


def _received(path: Path, rows: int, timeout_s: float = 30.0) -> dict[str, pa.Table]:
    """The recording a viewer is writing at ``path``, once every window series has ``rows`` rows
    (the last read if that never happens); a read of a file cut mid-record is retried."""
    deadline = time.monotonic() + timeout_s
    tables: dict[str, pa.Table] = {}
    while time.monotonic() < deadline:
        try:
            tables = read_recording(path)
        except (ValueError, OSError, RuntimeError):  # not created yet, or cut mid-record while written
            tables = {}
        if all(s.entity in tables and tables[s.entity].num_rows >= rows for s in WINDOW_SERIES):
            break
        time.sleep(0.2)
    return tables


@pytest.mark.filterwarnings("ignore:RRD file has no footer")  # a stream saved by the viewer has none
def test_spawn_streams_to_the_viewer_listening_on_its_port(tmp_path: Path, monkeypatch, make_windows) -> None:
    """``rr.spawn`` connects to a viewer already on the port instead of starting one: here that viewer
    is ``rerun --port P --save FILE`` (headless), and FILE gets every series of the dashboard."""
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    path = tmp_path / "viewer.rrd"
    command = [rerun_executable(), "--port", str(port), "--save", str(path)]
    viewer = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        _listening(port)
        monkeypatch.setenv("DISPLAY", ":99")  # has_display(); the stand-in opens no window
        with Dashboard("spawn", grpc_port=port) as dashboard:
            dashboard.log_windows(make_windows(10))
        tables = _received(path, 10)
    finally:
        viewer.send_signal(signal.SIGINT)
        try:
            viewer.wait(30)
        except subprocess.TimeoutExpired:  # a failed test leaves no viewer behind
            viewer.kill()
            viewer.wait()
            raise
    for series in WINDOW_SERIES:
        assert tables[series.entity].num_rows == 10, series.entity
