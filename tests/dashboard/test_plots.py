"""The field engineer's run figure: written at the asked size, invalid windows left out."""

from __future__ import annotations

import struct
from pathlib import Path

import numpy as np
import pytest

from daq.plots import plot_run, run_figure
from model.errors import ParameterError

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def png_size(path: Path) -> tuple[int, int]:
    """(width, height) in pixels from the PNG's IHDR chunk."""
    head = path.read_bytes()[:24]
    assert head[:8] == PNG_SIGNATURE and head[12:16] == b"IHDR"
    return struct.unpack(">II", head[16:24])


def model_curve() -> tuple[np.ndarray, np.ndarray]:
    slip = np.linspace(0.0, 1.0, 50)
    return slip, 12_000.0 * (1.0 - np.exp(-slip / 0.12))


def line(fig, gid: str):
    (found,) = [ln for ax in fig.axes for ln in ax.get_lines() if ln.get_gid() == gid]
    return found


def test_png_is_written_at_the_asked_size(tmp_path: Path, make_windows) -> None:
    out = plot_run(make_windows(50, invalid=[10]), tmp_path / "run.png", model_curve=model_curve(), title="t")
    assert out == tmp_path / "run.png"
    assert png_size(out) == (1800, 1200)
    small = plot_run(
        make_windows(5), tmp_path / "small.png", model_curve=None, title="t", size_in=(8, 6), dpi=50
    )
    assert png_size(small) == (400, 300)


def test_invalid_windows_are_gaps_not_zeros(make_windows) -> None:
    windows = make_windows(20, invalid=[4, 5, 12])
    fig = run_figure(windows, model_curve=model_curve(), title="t")
    force_kn = line(fig, "measured_force").get_ydata()
    assert np.isnan(force_kn[[4, 5, 12]]).all()
    assert np.isfinite(np.delete(force_kn, [4, 5, 12])).all()
    assert force_kn[6] == pytest.approx(11.0)  # 5 kN + 1 kN per window, plotted in kN
    slip_pct = line(fig, "slip").get_ydata()
    assert np.isnan(slip_pct[[4, 5, 12]]).all() and slip_pct[0] == pytest.approx(20.0)
    (points,) = [c for ax in fig.axes for c in ax.collections if c.get_gid() == "measured_points"]
    offsets = np.asarray(points.get_offsets())
    assert offsets.shape == (17, 2)
    assert np.all(offsets[:, 1] >= 5.0)  # no invalid window drawn at 0 kN


def test_model_curve_is_drawn_in_paper_units(make_windows) -> None:
    slip, force = model_curve()
    fig = run_figure(make_windows(5), model_curve=(slip, force), title="t")
    curve = line(fig, "model_curve")
    np.testing.assert_allclose(curve.get_xdata(), slip * 100.0)
    np.testing.assert_allclose(curve.get_ydata(), force / 1000.0)


def test_axes_are_labelled_with_units(make_windows) -> None:
    fig = run_figure(make_windows(5), title="t")
    labels = [ax.get_ylabel() for ax in fig.axes] + [ax.get_xlabel() for ax in fig.axes]
    for unit in ("[kN]", "[%]", "[m]", "[km/h]"):
        assert any(unit in label for label in labels), unit


def test_empty_run_and_bad_model_curve_are_refused(make_windows) -> None:
    with pytest.raises(ParameterError, match="windows is empty"):
        run_figure(make_windows(0), title="t")
    with pytest.raises(ParameterError, match="model_curve"):
        run_figure(make_windows(5), model_curve=(np.zeros(3), np.zeros(4)), title="t")


def test_slip_scale_is_not_crushed_by_a_start_up_spike(make_windows) -> None:
    windows = make_windows(200)
    windows.slip[0] = -0.47  # the start-up spike of a real run
    fig = run_figure(windows, title="t")
    (slip_axes,) = [ax for ax in fig.axes if ax.get_ylabel().startswith("slip")]
    low, high = slip_axes.get_ylim()
    assert low == pytest.approx(-5.0) and high == pytest.approx(45.0)  # 0..critical 40 %, 5-point margin


def test_fault_periods_are_shaded_and_the_k3gn_is_a_gap_during_a_radar_dropout(make_windows) -> None:
    windows = make_windows(20, faults={5: "radar_invalid", 6: "radar_invalid", 12: "frames_lost"})
    fig = run_figure(windows, title="t")
    k3gn = line(fig, "k3gn").get_ydata()
    assert np.isnan(k3gn[[5, 6]]).all() and np.isfinite(np.delete(k3gn, [5, 6])).all()
    spans = [p for ax in fig.axes for p in ax.patches if p.get_gid() == "fault"]
    assert len(spans) == 2 * 4  # two fault periods in each of the four panels along the path
    assert "fault period" in [
        t.get_text() for ax in fig.axes if ax.get_legend() for t in ax.get_legend().texts
    ]


def test_title_carries_the_verdicts(make_windows) -> None:
    fig = run_figure(make_windows(5), title="26kn-15pct-12kmh", verdicts={"model": "at_risk"})
    assert fig.get_suptitle() == "26kn-15pct-12kmh\nmodel verdict: at_risk"


def test_the_identified_curve_is_drawn_beside_the_surveyed_one(make_windows) -> None:
    slip, force = model_curve()
    fitted = (slip, 0.5 * force)
    fig = run_figure(make_windows(5), model_curve=(slip, force), fitted_curve=fitted, title="t")
    np.testing.assert_allclose(line(fig, "fitted_curve").get_ydata(), fitted[1] / 1000.0)
    assert "surveyed" in line(fig, "model_curve").get_label()
    assert "identified" in line(fig, "fitted_curve").get_label()
    with pytest.raises(ParameterError, match="fitted_curve"):
        run_figure(make_windows(5), fitted_curve=(np.zeros(3), np.zeros(4)), title="t")
