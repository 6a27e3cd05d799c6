"""The campaign's figures: tractive force against tyre deflation (both loads) and against speed.

Each point is a scenario's mean over its runs with its 95 % Student-t interval as error bars (none
with a single run). The speed figure overlays the conference paper's field means (P1 Sect 4, Tests
I and II). matplotlib's object API with the Agg canvas, in the style of :mod:`daq.plots`.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from daq.campaign.table import DEFLATION_SPEED_KMH, FIELD_SPEEDS_KMH
from daq.plots import _legend, _style
from model.validation import PAPER_FIELD_KN

FIELD_MARKERS = {"Test I": "s", "Test II": "D"}


def _series(ax: Axes, rows: Sequence[dict], x_key: str, label: str) -> None:
    rows = sorted((r for r in rows if r["force_kn_mean"] is not None), key=lambda r: r[x_key])
    if not rows:
        return
    x = [r[x_key] for r in rows]
    y = [r["force_kn_mean"] for r in rows]
    low = [0.0 if r["force_kn_ci_low"] is None else r["force_kn_mean"] - r["force_kn_ci_low"] for r in rows]
    high = [
        0.0 if r["force_kn_ci_high"] is None else r["force_kn_ci_high"] - r["force_kn_mean"] for r in rows
    ]
    ax.errorbar(x, y, yerr=[low, high], marker="o", capsize=3, label=label)


def _groups(rows: Sequence[dict], keys: tuple[str, ...]) -> dict[tuple, list[dict]]:
    out: dict[tuple, list[dict]] = {}
    for r in rows:
        out.setdefault(tuple(r[k] for k in keys), []).append(r)
    return out


def deflation_figure(rows: Sequence[dict]) -> Figure:
    """Force against inflation reduction at 12 km/h, one series per load and terrain.

    Parameters
    ----------
    rows : sequence of dict
        The campaign table's scenario rows.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    fig = Figure(figsize=(6.4, 4.2), layout="constrained")
    ax = fig.add_subplot()
    at_speed = [r for r in rows if r["target_speed_kmh"] == DEFLATION_SPEED_KMH]
    for (load, terrain), group in sorted(_groups(at_speed, ("load_kn", "terrain")).items()):
        _series(ax, group, "inflation_reduction_pct", f"{load:g} kN, {terrain}")
    ax.set_xlabel("tyre inflation reduction [%]")
    ax.set_ylabel("mean tractive force [kN]")
    _style(ax, f"Tractive force against tyre deflation, {DEFLATION_SPEED_KMH:g} km/h (95 % t-interval)")
    _legend(ax, loc="best")
    return fig


def speed_figure(rows: Sequence[dict]) -> Figure:
    """Force against target speed per load, inflation and terrain, with the field means overlaid.

    Parameters
    ----------
    rows : sequence of dict
        The campaign table's scenario rows.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.

    References
    ----------
    P1 Sect 4, Tests I and II (the field means).
    """
    fig = Figure(figsize=(6.4, 4.2), layout="constrained")
    ax = fig.add_subplot()
    keys = ("load_kn", "inflation_reduction_pct", "terrain")
    for (load, infl, terrain), group in sorted(_groups(rows, keys).items()):
        if len({r["target_speed_kmh"] for r in group}) > 1:
            _series(ax, group, "target_speed_kmh", f"campaign {load:g} kN, -{infl:g} %, {terrain}")
    for test, means in PAPER_FIELD_KN.items():
        ax.plot(
            FIELD_SPEEDS_KMH,
            means,
            FIELD_MARKERS[test],
            color="0.3",
            linestyle=":",
            label=f"P1 field, {test}",
        )
    ax.set_xlabel("target speed [km/h]")
    ax.set_ylabel("mean tractive force [kN]")
    _style(ax, "Tractive force against speed (95 % t-interval)")
    _legend(ax, loc="best")
    return fig


def save(fig: Figure, path: Path, dpi: int = 120) -> None:
    """Draw ``fig`` into a PNG at ``path``.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    path : pathlib.Path
        The PNG file.
    dpi : int, optional
        Resolution [dots per inch].
    """
    FigureCanvasAgg(fig)
    fig.savefig(path, dpi=dpi, format="png")
