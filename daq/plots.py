"""The field engineer's figure of a run, in the papers' style (P2 Figs 12-16).

Four panels along the 200 m path: (a) tractive force over distance with the model's prediction
(Figs 12, 14), (b) tractive force against slip with the model's traction-slip curve (Figs 13, 15,
16), (c) slip and predicted sinkage against their limits (Figs 6, 7), (d) true and theoretical speed
with the K3GN display. Plotted in the papers' units (kN, %, km/h); invalid windows are left out
(gaps), never drawn as zeros. Uses matplotlib's object API with the Agg canvas (no display, no
pyplot state).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from daq.outputs import atomic
from daq.records import K3GN_BLIND, WindowBatch
from model import parameters
from model.errors import ParameterError

MEASURED = "#1f77b4"
MODEL = "#d62728"
FITTED = "#9467bd"
SLIP = "#1f77b4"
SINKAGE = "#8c564b"
LIMIT = "#d62728"
CAUTION = "#e69f00"
THEORETICAL = "#ff7f0e"
K3GN = "#7f7f7f"
FAULT = "#d62728"

#: Percentiles [%] of the valid slips that set the slip panel's limits (a start-up spike outside
#: them is cut at the edge instead of crushing the scale).
SLIP_PERCENTILES = (1.0, 99.0)

KN_PER_N = 1e-3
PCT = 100.0
KMH_PER_MPS = 3.6


def _masked(values: np.ndarray, valid: np.ndarray | None = None) -> np.ndarray:
    """``values`` as floats with invalid or non-finite rows set to NaN (a gap in a line)."""
    out = np.asarray(values, dtype=float).copy()
    if valid is not None:
        out[~np.asarray(valid, dtype=bool)] = np.nan
    return out


def _style(ax: Axes, title: str | None = None) -> None:
    if title is not None:
        ax.set_title(title, loc="left", fontsize=10, fontweight="bold")
    ax.grid(True, color="0.88", linewidth=0.6)
    ax.set_axisbelow(True)
    for side in ("top", "right"):
        ax.spines[side].set_visible(False)


def _legend(ax: Axes, *, loc: str, ncols: int = 1) -> None:
    """A frameless legend inside ``ax`` that the layout ignores (a wide one must not shrink the axes)."""
    ax.legend(frameon=False, loc=loc, fontsize=8, ncols=ncols).set_in_layout(False)


def _name_line(ax: Axes, y: float, text: str, color: str, *, above: bool) -> None:
    """Name a horizontal limit line at its right end, just above or below it."""
    ax.text(
        0.99,
        y,
        text,
        transform=ax.get_yaxis_transform(),
        ha="right",
        va="bottom" if above else "top",
        fontsize=7,
        color=color,
        gid="limit_label",
    )


def fault_spans(w: WindowBatch) -> list[tuple[float, float]]:
    """Runs of consecutive windows with any fault flag set.

    Parameters
    ----------
    w : daq.records.WindowBatch
        The windows.

    Returns
    -------
    list of tuple of (float, float)
        (start, end) distances [m] of each run.
    """
    distance = np.asarray(w.distance_m, dtype=float)
    active = np.asarray(w.faults, dtype=np.uint32) != 0
    edges = np.diff(np.concatenate(([0], active.astype(np.int8), [0])))
    starts, stops = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1
    return [(float(distance[a]), float(distance[b])) for a, b in zip(starts, stops, strict=True)]


def _shade_faults(ax: Axes, spans: list[tuple[float, float]], *, label: bool = False) -> None:
    """Shade the fault periods; ``label`` names them once in the legend."""
    for k, (start, end) in enumerate(spans):
        name = "fault period" if label and k == 0 else None
        ax.axvspan(
            start, max(end, start + 0.5), color=FAULT, alpha=0.12, linewidth=0, label=name, gid="fault"
        )


def robust_slip_limits(slip: np.ndarray, critical: float) -> tuple[float, float]:
    """Slip panel limits [%].

    The 1st-99th percentile of the valid slips, widened to hold 0 and the critical slip, with a
    5-point margin.

    Parameters
    ----------
    slip : numpy.ndarray
        Slips [-] (NaN where invalid).
    critical : float
        The critical slip [-].

    Returns
    -------
    tuple of (float, float)
        Lower and upper limit [%].
    """
    pct = np.asarray(slip, dtype=float) * PCT
    pct = pct[np.isfinite(pct)]
    low, high = np.percentile(pct, SLIP_PERCENTILES) if pct.size else (0.0, critical * PCT)
    return min(float(low), 0.0) - 5.0, max(float(high), critical * PCT) + 5.0


def _force_over_distance(ax: Axes, w: WindowBatch) -> None:
    distance = np.asarray(w.distance_m, dtype=float)
    measured = _masked(w.tractive_force_n, w.force_valid) * KN_PER_N
    ax.plot(
        distance, measured, color=MEASURED, linewidth=0.8, alpha=0.85, label="measured", gid="measured_force"
    )
    model = _masked(w.model_force_n) * KN_PER_N
    ax.plot(distance, model, color=MODEL, linewidth=1.6, label="model at measured slip", gid="model_force")
    ax.set_xlabel("travel distance [m]")
    ax.set_ylabel("tractive force $F_t$ [kN]")
    _style(ax, "(a) Tractive force along the path")
    _legend(ax, loc="best")


Curve = tuple[np.ndarray, np.ndarray]


def _curve(ax: Axes, curve: Curve, **style: str) -> None:
    """A model's traction-slip curve, (slip [-], force [N]) drawn in % and kN."""
    slip, force = curve
    ax.plot(slip * PCT, force * KN_PER_N, linewidth=1.6, **style)


def _traction_slip(
    ax: Axes, w: WindowBatch, model_curve: Curve | None, fitted_curve: Curve | None, critical_slip: float
) -> None:
    slip = np.asarray(w.slip, dtype=float)
    force = np.asarray(w.tractive_force_n, dtype=float)
    valid = np.asarray(w.force_valid, bool) & np.asarray(w.slip_valid, bool)
    valid &= np.isfinite(slip) & np.isfinite(force)
    ax.scatter(
        slip[valid] * PCT,
        force[valid] * KN_PER_N,
        s=9,
        color=MEASURED,
        alpha=0.55,
        linewidths=0,
        label=f"measured ({int(valid.sum())} windows)",
        gid="measured_points",
    )
    if model_curve is not None:
        label = "model (surveyed soil)" if fitted_curve is not None else "model"
        _curve(ax, model_curve, color=MODEL, label=label, gid="model_curve")
    if fitted_curve is not None:
        label = "model (soil identified from this run)"
        _curve(ax, fitted_curve, color=FITTED, linestyle="--", label=label, gid="fitted_curve")
    critical = critical_slip * PCT
    ax.axvline(critical, color=LIMIT, linewidth=1.0, linestyle=":", label=f"critical slip {critical:g} %")
    ax.set_xlabel("slip $i$ [%]")
    ax.set_ylabel("tractive force $F_t$ [kN]")
    _style(ax, "(b) Traction-slip relationship")
    _legend(ax, loc="best")


def _slip_and_sinkage(top: Axes, bottom: Axes, w: WindowBatch, limits: parameters.Limits) -> None:
    distance = np.asarray(w.distance_m, dtype=float)
    top.plot(
        distance, _masked(w.slip, w.slip_valid) * PCT, color=SLIP, linewidth=1.0, label="slip", gid="slip"
    )
    critical = limits.critical_slip * PCT
    top.axhline(critical, color=LIMIT, linewidth=1.0, linestyle=":")
    _name_line(top, critical, f"critical slip {critical:g} %", LIMIT, above=False)
    top.set_ylim(*robust_slip_limits(_masked(w.slip, w.slip_valid), limits.critical_slip))
    top.set_ylabel("slip $i$ [%]")
    top.tick_params(labelbottom=False)
    _style(top, "(c) Slip and predicted sinkage against their limits")

    bottom.plot(
        distance,
        _masked(w.predicted_sinkage_m),
        color=SINKAGE,
        linewidth=1.2,
        label="predicted sinkage",
        gid="sinkage",
    )
    critical = " / ".join(f"{z:.2f}" for z in limits.critical_sinkage_m)
    for z in limits.critical_sinkage_m:
        bottom.axhline(z, color=CAUTION, linewidth=0.9, linestyle="--")
    clearance = limits.ground_clearance_m
    bottom.axhline(clearance, color=LIMIT, linewidth=0.9, linestyle="--")
    # the limits are named on their lines, inside the panel (a legend here ran into the next panel)
    _name_line(bottom, min(limits.critical_sinkage_m), f"critical sinkage {critical} m", CAUTION, above=False)
    _name_line(bottom, clearance, f"ground clearance {clearance:.2f} m", LIMIT, above=True)
    bottom.set_ylim(0.0, clearance * 1.4)
    bottom.set_xlabel("travel distance [m]")
    bottom.set_ylabel("sinkage $z$ [m]")
    _style(bottom)
    _legend(bottom, loc="upper left")


def _speeds(ax: Axes, w: WindowBatch) -> None:
    distance = np.asarray(w.distance_m, dtype=float)
    for speed, color, label, gid in (
        (w.v_true_mps, MEASURED, "true (radar)", "v_true"),
        (w.v_theoretical_mps, THEORETICAL, "theoretical (wheel pickup)", "v_theoretical"),
    ):
        ax.plot(distance, _masked(speed) * KMH_PER_MPS, color=color, linewidth=1.0, label=label, gid=gid)
    blind = (np.asarray(w.faults, dtype=np.uint32) & K3GN_BLIND) != 0
    ax.plot(
        distance,
        _masked(w.k3gn_display, ~blind) * KMH_PER_MPS,
        color=K3GN,
        linewidth=0.8,
        linestyle="--",
        label="K3GN display (gaps: radar dropout or K3GN off line)" if blind.any() else "K3GN display",
        gid="k3gn",
    )
    ax.set_xlabel("travel distance [m]")
    ax.set_ylabel("speed [km/h]")
    ax.set_ylim(bottom=0.0)
    _style(ax, "(d) True and theoretical speed")
    _legend(ax, loc="best")


def _checked(curve: Curve | None, name: str) -> Curve | None:
    """``curve`` as two float arrays, or a ParameterError naming it when they are not 1-D of one length."""
    if curve is None:
        return None
    arrays = tuple(np.asarray(c, dtype=float) for c in curve)
    if len(arrays) != 2 or arrays[0].ndim != 1 or arrays[0].shape != arrays[1].shape:
        shapes = [c.shape for c in arrays]
        raise ParameterError(f"plot_run: {name} must be two 1-D arrays of equal length, got {shapes}")
    return arrays[0], arrays[1]


def run_figure(
    windows: WindowBatch,
    *,
    model_curve: Curve | None = None,
    fitted_curve: Curve | None = None,
    limits: parameters.Limits | None = None,
    title: str = "LGP-30 traction run",
    size_in: tuple[float, float] = (12.0, 8.0),
    verdicts: dict[str, str] | None = None,
) -> Figure:
    """The 2x2 figure of a run (see the module docstring); not drawn until saved.

    Fault periods (windows with any fault flag) are shaded in the panels along the path.

    Parameters
    ----------
    windows : daq.records.WindowBatch
        The run's windows.
    model_curve : tuple of (array_like, array_like), optional
        (slip [-], tractive force [N]) of the model's traction-slip curve, or None.
    fitted_curve : tuple of (array_like, array_like), optional
        The same with the soil identified from the run (:mod:`model.identify`), or None.
    limits : model.parameters.Limits, optional
        Mobility limits, default the papers' (:func:`model.parameters.limits`).
    title : str, optional
        The figure's title.
    size_in : tuple of (float, float), optional
        Figure width and height [in].
    verdicts : dict of str to str, optional
        Mobility verdicts to show under the title, e.g. ``{"model": "at_risk"}``.

    Returns
    -------
    matplotlib.figure.Figure
        The figure (on an Agg canvas).

    Raises
    ------
    model.errors.ParameterError
        If ``windows`` is empty, or a curve is not two 1-D arrays of equal length.
    """
    if len(windows) == 0:
        raise ParameterError("plot_run: windows is empty (no window to plot)")
    model_curve, fitted_curve = _checked(model_curve, "model_curve"), _checked(fitted_curve, "fitted_curve")
    limits = limits or parameters.limits()
    fig = Figure(figsize=size_in, layout="constrained")
    FigureCanvasAgg(fig)
    grid = fig.add_gridspec(2, 2)
    force = fig.add_subplot(grid[0, 0])
    _force_over_distance(force, windows)
    _traction_slip(fig.add_subplot(grid[0, 1]), windows, model_curve, fitted_curve, limits.critical_slip)
    along = grid[1, 0].subgridspec(2, 1, hspace=0.05)
    slip = fig.add_subplot(along[0], sharex=force)
    sinkage = fig.add_subplot(along[1], sharex=force)
    _slip_and_sinkage(slip, sinkage, windows, limits)
    speeds = fig.add_subplot(grid[1, 1], sharex=force)
    _speeds(speeds, windows)
    spans = fault_spans(windows)
    for ax in (force, slip, sinkage, speeds):
        _shade_faults(ax, spans, label=ax is speeds)
    if spans:
        _legend(speeds, loc="best")
    if verdicts:
        title += "\n" + ", ".join(f"{k} verdict: {v}" for k, v in verdicts.items())
    fig.suptitle(title, fontsize=13, fontweight="bold")
    fig.supxlabel(_summary(windows), fontsize=9, color="0.35")
    return fig


def _summary(w: WindowBatch) -> str:
    """One line: distance, valid windows, mean slip, mean measured vs model force where both exist."""
    valid = np.asarray(w.force_valid, bool) & np.isfinite(np.asarray(w.tractive_force_n, dtype=float))
    slip = _masked(w.slip, w.slip_valid)
    distance = np.nanmax(np.asarray(w.distance_m, dtype=float), initial=0.0)
    parts = [f"{distance:.0f} m", f"{int(valid.sum())}/{len(w)} windows with a valid force"]
    if np.isfinite(slip).any():
        parts.append(f"mean slip {np.nanmean(slip) * PCT:.0f} %")
    model = _masked(w.model_force_n)
    both = valid & np.isfinite(model)
    if both.any():
        measured = np.mean(np.asarray(w.tractive_force_n, dtype=float)[both]) * KN_PER_N
        parts.append(
            f"mean $F_t$ {measured:.1f} kN measured vs {np.mean(model[both]) * KN_PER_N:.1f} kN model"
        )
    return ", ".join(parts)


def plot_run(
    windows: WindowBatch,
    out_png: str | os.PathLike[str],
    *,
    model_curve: Curve | None = None,
    fitted_curve: Curve | None = None,
    limits: parameters.Limits | None = None,
    title: str = "LGP-30 traction run",
    size_in: tuple[float, float] = (12.0, 8.0),
    dpi: int = 150,
    verdicts: dict[str, str] | None = None,
    force: bool = False,
) -> Path:
    """Write the run's figure to ``out_png`` (``size_in * dpi`` pixels).

    The file is written whole or not at all, and an existing one is replaced only with ``force``
    (:func:`daq.outputs.atomic`).

    Parameters
    ----------
    windows : daq.records.WindowBatch
        The run's windows.
    out_png : str or os.PathLike
        The PNG file.
    model_curve : tuple of (array_like, array_like), optional
        (slip [-], tractive force [N]) of the model's traction-slip curve, or None.
    fitted_curve : tuple of (array_like, array_like), optional
        The same with the soil identified from the run (:mod:`model.identify`), or None.
    limits : model.parameters.Limits, optional
        Mobility limits, default the papers' (:func:`model.parameters.limits`).
    title : str, optional
        The figure's title.
    size_in : tuple of (float, float), optional
        Figure width and height [in].
    dpi : int, optional
        Resolution [dots per inch].
    verdicts : dict of str to str, optional
        Mobility verdicts to show under the title, e.g. ``{"model": "at_risk"}``.
    force : bool, optional
        Replace an existing file.

    Returns
    -------
    pathlib.Path
        The PNG's path.
    """
    fig = run_figure(
        windows,
        model_curve=model_curve,
        fitted_curve=fitted_curve,
        limits=limits,
        title=title,
        size_in=size_in,
        verdicts=verdicts,
    )
    path = Path(out_png)
    with atomic(path, force=force) as out:
        fig.savefig(out, dpi=dpi, format="png")
    return path
