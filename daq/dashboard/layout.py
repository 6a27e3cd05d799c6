"""What the dashboard shows and where: entity paths, series styles, units and the blueprint.

Entity paths are named by meaning (``/vehicle/speed/radar``, ``/traction/measured``, ``/slip``,
``/sinkage/predicted``, ``/bus/rate/lost`` ...). Values are shown in the summary's engineering units
(force in kN, speed in km/h, slip in %, pressure in kPa, sinkage in m); each :class:`Series` holds
the factor from the logger's SI value. Time plots show a trailing window: the latest data at the
right edge of a window whose length is an option (``--rerun-window``).
"""

from __future__ import annotations

from dataclasses import dataclass

import rerun as rr
import rerun.blueprint as rrb

from daq.dashboard.options import DEFAULT_WINDOW_S
from model.parameters import Limits

#: Timeline of the windows' simulated time ``t_ns`` (a duration timeline, integer nanoseconds).
SIM_TIME = "sim_time"
#: Timeline of the distance travelled, in integer millimetres (Rerun timelines are integers).
DISTANCE = "distance_mm"

SPEED = "/vehicle/speed"
TRACTION = "/traction"
SLIP = "/slip"
SINKAGE = "/sinkage"
PRESSURE = "/pressure"
VERDICT = "/verdict"
#: The verdict from the measurement alone (:attr:`daq.records.WindowBatch.measured_verdict`).
MEASURED_VERDICT = "/verdict/measured"
CHECKS = "/verdict/checks"
FAULTS = "/faults"
#: One lane among the verdict's: 'active' while any fault flag is set (which one: the faults tab).
FAULT_PERIODS = "/verdict/faults"
BUS_RATE = "/bus/rate"
BUS_LOAD = "/bus/load"
EVENTS = "/events"
#: The current values (a markdown document, rewritten per batch of windows).
READOUT = "/readout"
#: The traction-slip plane: measured windows as points, model curves as lines, drawn axes.
PLANE = "/traction_slip"

#: Factors from the logger's SI units to the dashboard's (those of the summary).
KN_PER_N = 1e-3
KMH_PER_MPS = 3.6
PCT = 100.0
KPA_PER_PA = 1e-3

Rgb = tuple[int, int, int]

BLUE: Rgb = (31, 119, 180)
ORANGE: Rgb = (255, 127, 14)
GREEN: Rgb = (44, 160, 44)
RED: Rgb = (214, 39, 40)
PURPLE: Rgb = (148, 103, 189)
BROWN: Rgb = (140, 86, 75)
GREY: Rgb = (127, 127, 127)
AMBER: Rgb = (230, 159, 0)


@dataclass(frozen=True)
class Series:
    """One time series of the dashboard: the :class:`~daq.records.WindowBatch` column it shows.

    Parameters
    ----------
    entity : str
        Entity path.
    column : str
        Column of the batch.
    valid : str or None
        Its validity column, or None.
    label : str
        Legend name with unit.
    color : tuple of (int, int, int)
        RGB.
    width : float, optional
        Line width [ui points].
    scale : float, optional
        Factor from the column's SI unit to the unit of ``label``.
    """

    entity: str
    column: str
    valid: str | None
    label: str
    color: Rgb
    width: float = 1.5
    scale: float = 1.0


#: The per-window series. Rows where ``valid`` is False or the value is not finite become gaps.
WINDOW_SERIES = (
    Series(f"{SPEED}/radar", "v_true_mps", None, "true speed, radar [km/h]", BLUE, 2.0, KMH_PER_MPS),
    Series(
        f"{SPEED}/wheel", "v_theoretical_mps", None, "theoretical, pickup [km/h]", ORANGE, 1.5, KMH_PER_MPS
    ),
    Series(f"{SPEED}/k3gn", "k3gn_display", None, "K3GN display [km/h]", GREY, 1.0, KMH_PER_MPS),
    Series(
        f"{TRACTION}/measured", "tractive_force_n", "force_valid", "measured F_t [kN]", BLUE, 1.5, KN_PER_N
    ),
    Series(f"{TRACTION}/model", "model_force_n", None, "model F_t at measured slip [kN]", RED, 2.0, KN_PER_N),
    Series(
        f"{TRACTION}/residual", "residual_n", None, "residual, measured - model [kN]", PURPLE, 1.5, KN_PER_N
    ),
    Series(f"{TRACTION}/variability", "variability_pct", None, "variability [%]", BROWN),
    Series(SLIP, "slip", "slip_valid", "slip [%]", BLUE, 1.5, PCT),
    Series(f"{SINKAGE}/predicted", "predicted_sinkage_m", None, "predicted sinkage z [m]", BLUE, 2.0),
    Series(
        f"{PRESSURE}/contact", "contact_pressure_pa", None, "contact pressure [kPa]", RED, 2.0, KPA_PER_PA
    ),
    Series(
        f"{PRESSURE}/terrain", "terrain_pressure_pa", None, "terrain pressure [kPa]", GREEN, 2.0, KPA_PER_PA
    ),
)

#: Mobility checks of the batch, shown as ok/exceeded lanes under :data:`CHECKS`.
CHECK_COLUMNS = {
    "sinkage": "sinkage_ok",
    "clearance": "clearance_ok",
    "pressure": "pressure_ok",
    "slip": "slip_ok",
}
CHECK_STATES = ("ok", "exceeded")

#: Colours of the verdict states of :data:`daq.records.VERDICTS`.
VERDICT_COLORS: dict[str, Rgb] = {"mobile": GREEN, "at_risk": AMBER, "immobile": RED, "unknown": GREY}

#: State of an active fault lane; an inactive fault is a reset (a gap in its lane).
FAULT_ACTIVE = "active"

#: Bus-statistics rate series [frames/s]: entity leaf -> (legend name, colour).
BUS_RATES: dict[str, tuple[str, Rgb]] = {
    "received": ("received [1/s]", BLUE),
    "decoded": ("decoded [1/s]", GREEN),
    "lost": ("lost (counter gaps) [1/s]", RED),
    "rejected": ("rejected [1/s]", ORANGE),
    "error_frames": ("error frames [1/s]", PURPLE),
    "queue_overflow": ("queue overflow [1/s]", BROWN),
}


@dataclass(frozen=True)
class LimitLine:
    """A constant limit drawn as a series: entity path, value (in the series' unit), legend name, colour.

    Parameters
    ----------
    entity : str
        Entity path.
    value : float
        The limit, in the series' unit.
    label : str
        Legend name.
    color : tuple of (int, int, int)
        RGB.
    """

    entity: str
    value: float
    label: str
    color: Rgb


def limit_lines(limits: Limits) -> tuple[LimitLine, ...]:
    """The limit lines: critical slip, the critical sinkages and the ground clearance [P2 Sect 3].

    Parameters
    ----------
    limits : model.parameters.Limits
        The mobility limits.

    Returns
    -------
    tuple of LimitLine
        Critical slip [%], each critical sinkage [m], ground clearance [m].
    """
    critical = limits.critical_slip * PCT
    lines = [LimitLine(f"{SLIP}/limit", critical, f"critical slip {critical:g} %", RED)]
    for z in limits.critical_sinkage_m:
        mm = round(z * 1000)
        lines.append(LimitLine(f"{SINKAGE}/critical_{mm}mm", z, f"critical sinkage {z:g} m", AMBER))
    clearance = limits.ground_clearance_m
    lines.append(
        LimitLine(f"{SINKAGE}/ground_clearance", clearance, f"ground clearance {clearance:g} m", RED)
    )
    return tuple(lines)


#: Fixed y ranges where an automatic one would be crushed by a start-up spike or would hide a limit:
#: slip [%], sinkage [m] (up to just above the ground clearance). Values outside lie beyond the edge
#: (zoom out to see them).
SLIP_RANGE_PCT = (-10.0, 60.0)
SINKAGE_RANGE_M = (0.0, 0.55)
#: Speed [km/h]: up to above the fastest target speed (12 km/h) with the wheel's slip on top.
SPEED_RANGE_KMH = (0.0, 20.0)


def trailing_window(window_s: float) -> tuple[rr.TimeRange, rrb.VisibleTimeRange]:
    """The x range and the data range of a time plot: the last ``window_s`` seconds up to the cursor.

    Live, the viewer's cursor follows the newest data, so that sits at the right edge.

    Parameters
    ----------
    window_s : float
        Length of the window [s].

    Returns
    -------
    view_range : rerun.TimeRange
        The x range of the plot.
    data_range : rerun.blueprint.VisibleTimeRange
        The data shown, on the ``sim_time`` timeline.
    """
    start = rrb.TimeRangeBoundary.cursor_relative(seconds=-window_s)
    end = rrb.TimeRangeBoundary.cursor_relative()
    return rr.TimeRange(start=start, end=end), rrb.VisibleTimeRange(SIM_TIME, start=start, end=end)


def blueprint(window_s: float = DEFAULT_WINDOW_S) -> rrb.Blueprint:
    """The dashboard: a 'Live' tab and the 'Faults & bus' tab; time plots trail by ``window_s`` [s].

    Live: verdict, check and fault lanes on top; the current values, the traction-slip plane and
    the measured vs model force in the middle; speed, slip, sinkage and pressure below. Legends are
    off (the view titles name the series and their colours), so nothing sits on the data.

    Parameters
    ----------
    window_s : float, optional
        Length of the time plots' trailing window [s].

    Returns
    -------
    rerun.blueprint.Blueprint
        The layout.
    """
    view_range, data_range = trailing_window(window_s)
    time_axis = rrb.TimeAxis(link="Independent", view_range=view_range)

    def series_view(
        origin: str,
        name: str,
        contents: str | list[str] = "$origin/**",
        y_range: tuple[float, float] | None = None,
    ) -> rrb.TimeSeriesView:
        return rrb.TimeSeriesView(
            origin=origin,
            contents=contents,
            name=name,
            axis_x=time_axis,
            axis_y=None if y_range is None else rrb.ScalarAxis(range=y_range),
            plot_legend=rrb.PlotLegend(visible=False),
            time_ranges=data_range,
        )

    lanes = rrb.Horizontal(
        rrb.StateTimelineView(
            origin=VERDICT,
            contents=["$origin", MEASURED_VERDICT, FAULT_PERIODS],
            name="Mobility: model and measured verdicts, fault periods",
            time_view=time_axis,
        ),
        rrb.StateTimelineView(origin=CHECKS, name="Mobility checks", time_view=time_axis),
    )
    plane = rrb.Spatial2DView(
        origin=PLANE,
        name="Traction-slip: measured windows (blue), model on the surveyed terrain (red)",
        background=(255, 255, 255),
        time_ranges=rrb.VisibleTimeRange(
            SIM_TIME, start=rrb.TimeRangeBoundary.infinite(), end=rrb.TimeRangeBoundary.cursor_relative()
        ),
    )
    live = rrb.Vertical(
        lanes,
        rrb.Horizontal(
            rrb.TextDocumentView(origin=READOUT, name="Now"),
            plane,
            series_view(
                TRACTION,
                "Tractive force [kN]: measured (blue), model at measured slip (red)",
                [f"{TRACTION}/measured", f"{TRACTION}/model"],
            ),
            column_shares=[1, 2, 2],
        ),
        rrb.Horizontal(
            series_view(
                SPEED, "Speed [km/h]: radar (blue), pickup (orange), K3GN (grey)", y_range=SPEED_RANGE_KMH
            ),
            series_view(SLIP, "Slip [%] and its critical value (red)", y_range=SLIP_RANGE_PCT),
            series_view(
                SINKAGE, "Predicted sinkage [m]: critical (amber), clearance (red)", y_range=SINKAGE_RANGE_M
            ),
            series_view(PRESSURE, "Pressure [kPa]: contact (red), terrain (green)"),
        ),
        row_shares=[3, 4, 3],
        name="Live",
    )
    diagnostics = rrb.Vertical(
        rrb.StateTimelineView(origin=FAULTS, name="Fault flags", time_view=time_axis),
        rrb.Horizontal(
            series_view(BUS_RATE, "Bus rates [frames/s]"),
            series_view(BUS_LOAD, "Bus load [-]"),
            series_view(f"{TRACTION}/residual", "Residual, measured - model [kN]"),
            series_view(f"{TRACTION}/variability", "Variability [%]"),
        ),
        rrb.TextLogView(origin=EVENTS, name="Events"),
        row_shares=[1, 2, 1],
        name="Faults & bus",
    )
    return rrb.Blueprint(
        rrb.Tabs(live, diagnostics, active_tab=0),
        rrb.TimePanel(timeline=SIM_TIME, state="collapsed"),
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
    )
