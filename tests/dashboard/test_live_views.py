"""The live views: engineering units, the read-out, the traction-slip plane, the trailing window."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
import rerun as rr

from daq.curves import CURVE_SLIPS
from daq.dashboard import Dashboard
from daq.dashboard.layout import FAULT_PERIODS, MEASURED_VERDICT, PLANE, READOUT, blueprint
from daq.dashboard.plane import HEIGHT, WIDTH, Plane
from daq.dashboard.readout import NO_VALUE, readout_markdown
from daq.records import VERDICTS
from daq.sinks import DashboardSink
from model.errors import ParameterError
from model.identify import TractionFit

from .test_save import column_named, read_recording


def test_readout_shows_the_latest_valid_values_in_the_summary_units(make_windows) -> None:
    batch = make_windows(5, invalid=[4])  # the last window has no valid force or slip
    text = readout_markdown(batch, path_length_m=200.0)
    distance = batch.distance_m[-1]
    assert f"{distance:.1f} m of 200 m ({100 * distance / 200:.0f} %)" in text
    assert "9.6 km/h" in text  # 12 km/h theoretical at 20 % slip
    assert "slip 20.0 %" in text
    assert "**8.00 kN**" in text  # row 3 (5 + 3 kN), the last valid one; row 4 is invalid
    assert "**7.00 kN**" in text  # the model
    assert "**mobile**" in text


def test_readout_says_no_value_rather_than_inventing_one(make_windows) -> None:
    batch = make_windows(3, invalid=[0, 1, 2])
    text = readout_markdown(batch, path_length_m=None)
    assert f"slip {NO_VALUE}" in text and f"**{NO_VALUE}**" in text
    assert " of " not in text.splitlines()[0]  # no path length, no progress


def test_plane_maps_slip_and_force_and_clips_spikes_to_its_edge() -> None:
    plane = Plane(slip_max_pct=80.0, force_max_kn=20.0)
    pos = plane.positions(np.array([0.0, 0.4, -0.47, 2.0]), np.array([0.0, 10e3, 5e3, 50e3]))
    np.testing.assert_allclose(pos[:, 0], [0.0, WIDTH / 2, 0.0, WIDTH])
    np.testing.assert_allclose(pos[:, 1], [0.0, -HEIGHT / 2, -HEIGHT / 4, -HEIGHT])  # y up is negative
    assert Plane.for_curve(np.array([1e3, 14e3, 9e3])).force_max_kn == 20.0  # 14 kN * 1.4 -> 20 kN


def test_dashboard_logs_readout_plane_points_model_curve_and_fault_periods(
    tmp_path: Path, make_windows
) -> None:
    path = tmp_path / "run.rrd"
    with Dashboard("save", path, path_length_m=200.0) as dashboard:
        dashboard.log_model_curve(np.linspace(0.02, 0.8, 5), np.linspace(20e3, 5e3, 5))
        dashboard.log_windows(make_windows(10, invalid=[3], faults={6: "radar_invalid"}))
    tables = read_recording(path)
    points = column_named(tables[f"{PLANE}/measured"], "positions")
    assert len(points) == 10 and points[3] == [] and sum(1 for p in points if p) == 9
    (doc,) = column_named(tables[READOUT], "text")
    assert "of 200 m" in (doc[0] if isinstance(doc, list) else doc)
    assert column_named(tables[FAULT_PERIODS], "state") == [[""], ["active"], [""]]
    static = {c.entity_path for c in rr.chunk.RrdReader(path).stream() if c.is_static}
    assert {f"{PLANE}/model_surveyed", f"{PLANE}/axes", f"{PLANE}/ticks"} <= static


def test_bad_model_curve_and_window_are_refused(tmp_path: Path) -> None:
    with Dashboard("save", tmp_path / "a.rrd") as dashboard:
        with pytest.raises(ParameterError, match="equal length"):
            dashboard.log_model_curve(np.zeros(3), np.zeros(4))
        with pytest.raises(ParameterError, match="which must be one of"):
            dashboard.log_model_curve(np.zeros(3), np.zeros(3), which="fitted")
    with pytest.raises(ParameterError, match=r"--rerun-window: .* got -5"):
        Dashboard("off", window_s=-5.0)


def test_time_plots_trail_the_cursor_by_the_window(tmp_path: Path) -> None:
    """The blueprint's time axes are their own (not the global range) and end at the cursor,
    ``window_s`` long: the latest data sits at the right edge."""
    path = tmp_path / "bp.rbl"
    blueprint(42.0).save("lgp30", path)
    reader = rr.chunk.RrdReader(path)
    ranges, links = [], []
    for chunk in reader.stream(store=reader.blueprints()[0]):
        batch = chunk.to_record_batch()
        for name in batch.schema.names:
            if name.endswith("TimeAxis:view_range"):
                ranges.append(batch.column(name).flatten())
            if name.endswith("TimeAxis:link"):
                links += batch.column(name).to_pylist()
    assert ranges and links, "no TimeAxis in the blueprint"
    cursor_relative = 1  # the union's type code (rerun's TimeRangeBoundary)
    for bounds in ranges:
        for field, value in (("start", -42 * 10**9), ("end", 0)):
            boundary = bounds.field(field)
            assert boundary.type_codes.to_pylist() == [cursor_relative] * len(bounds), field
            assert boundary.to_pylist() == [value] * len(bounds), field
    assert all(link == [1] for link in links), links  # LinkAxis.Independent


def test_measured_and_model_verdicts_each_have_a_lane_and_a_readout(tmp_path: Path, make_windows) -> None:
    batch = make_windows(6, verdicts=["mobile"] * 3 + ["at_risk"] * 3)
    measured = np.asarray([VERDICTS.index("mobile")] * 5 + [VERDICTS.index("immobile")], dtype=np.uint8)
    batch = dataclasses.replace(batch, measured_verdict=measured)
    text = readout_markdown(batch, None)
    assert "| measured | **immobile** |" in text and "| model | **at_risk** |" in text
    path = tmp_path / "run.rrd"
    with Dashboard("save", path) as dashboard:
        dashboard.log_windows(batch)
    tables = read_recording(path)
    assert column_named(tables[MEASURED_VERDICT], "state") == [["mobile"], ["immobile"]]
    assert column_named(tables["/verdict"], "state") == [["mobile"], ["at_risk"]]


def test_k3gn_is_a_gap_while_the_radar_is_out(tmp_path: Path, make_windows) -> None:
    path = tmp_path / "run.rrd"
    with Dashboard("save", path) as dashboard:
        dashboard.log_windows(make_windows(8, faults={5: "radar_invalid", 6: "k3gn_comms"}))
    k3gn = column_named(read_recording(path)["/vehicle/speed/k3gn"], "scalars")
    assert k3gn[5] == [] and k3gn[6] == [] and k3gn[4] == [pytest.approx(9.6)]  # km/h


def test_a_refit_draws_the_identified_curve_on_the_plane_and_a_failed_fit_draws_none(tmp_path: Path) -> None:
    values = {"traction_capacity_n": 2e4, "shear_slip_scale": 0.08}
    fit = TractionFit(True, values, {k: (v, v) for k, v in values.items()}, 100, 50.0, 300.0, 5.0, 200.0)
    drawn = {}
    for name, refit in (("fit", fit), ("failed", dataclasses.replace(fit, identified=False))):
        path = tmp_path / f"{name}.rrd"
        with Dashboard("save", path, path_length_m=200.0) as dashboard:
            dashboard.log_model_curve(CURVE_SLIPS, np.linspace(20e3, 5e3, CURVE_SLIPS.size))
            DashboardSink(dashboard).write_identification(0, refit)
        drawn[name] = {c.entity_path for c in rr.chunk.RrdReader(path).stream() if c.is_static}
    assert f"{PLANE}/model_identified" in drawn["fit"]
    assert f"{PLANE}/model_identified" not in drawn["failed"]
