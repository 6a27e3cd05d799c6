"""What the dashboard shows and where: entity paths, series styles and the blueprint.

Entity paths are named by meaning (``/vehicle/speed/radar``, ``/traction/measured``, ``/slip``,
``/sinkage/predicted``, ``/bus/rate/lost`` ...). Values keep the logger's SI units (slip is a
fraction, force in N, sinkage in m, speed in m/s); the series names carry the unit.
"""

from __future__ import annotations

from dataclasses import dataclass

import rerun.blueprint as rrb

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
CHECKS = "/verdict/checks"
FAULTS = "/faults"
BUS_RATE = "/bus/rate"
BUS_LOAD = "/bus/load"
EVENTS = "/events"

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

    :entity: entity path; :column: column of the batch; :valid: its validity column or None;
    :label: legend name with unit; :color: RGB; :width: line width [ui points].
    """

    entity: str
    column: str
    valid: str | None
    label: str
    color: Rgb
    width: float = 1.5


#: The per-window series. Rows where ``valid`` is False or the value is not finite become gaps.
WINDOW_SERIES = (
    Series(f"{SPEED}/radar", "v_true_mps", None, "true speed, radar [m/s]", BLUE),
    Series(f"{SPEED}/wheel", "v_theoretical_mps", None, "theoretical speed, pickup [m/s]", ORANGE),
    Series(f"{SPEED}/k3gn", "k3gn_display", None, "K3GN display [m/s]", GREY, 1.0),
    Series(f"{TRACTION}/measured", "tractive_force_n", "force_valid", "measured F_t [N]", BLUE),
    Series(f"{TRACTION}/model", "model_force_n", None, "model F_t at measured slip [N]", RED),
    Series(f"{TRACTION}/residual", "residual_n", None, "residual, measured - model [N]", PURPLE),
    Series(f"{TRACTION}/variability", "variability_pct", None, "variability [%]", BROWN),
    Series(SLIP, "slip", "slip_valid", "slip [-]", BLUE),
    Series(f"{SINKAGE}/predicted", "predicted_sinkage_m", None, "predicted sinkage z [m]", BLUE),
    Series(f"{PRESSURE}/contact", "contact_pressure_pa", None, "ground contact pressure [Pa]", RED),
    Series(f"{PRESSURE}/terrain", "terrain_pressure_pa", None, "terrain normal pressure [Pa]", GREEN),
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
    """A constant limit drawn as a series: entity path, value (SI), legend name, colour."""

    entity: str
    value: float
    label: str
    color: Rgb


def limit_lines(limits: Limits) -> tuple[LimitLine, ...]:
    """The limit lines: critical slip, the critical sinkages and the ground clearance [P2 Sect 3]."""
    lines = [LimitLine(f"{SLIP}/limit", limits.critical_slip, f"critical slip {limits.critical_slip:g}", RED)]
    for z in limits.critical_sinkage_m:
        mm = round(z * 1000)
        lines.append(LimitLine(f"{SINKAGE}/critical_{mm}mm", z, f"critical sinkage {z:g} m", AMBER))
    clearance = limits.ground_clearance_m
    lines.append(
        LimitLine(f"{SINKAGE}/ground_clearance", clearance, f"ground clearance {clearance:g} m", RED)
    )
    return tuple(lines)


def blueprint() -> rrb.Blueprint:
    """The dashboard's layout: a 'Traction' tab and a 'Faults & bus' tab, time axes linked."""

    def series_view(origin: str, name: str, contents: str | list[str] = "$origin/**") -> rrb.TimeSeriesView:
        return rrb.TimeSeriesView(
            origin=origin,
            contents=contents,
            name=name,
            axis_x=rrb.TimeAxis(link="LinkToGlobal"),
            plot_legend=rrb.PlotLegend(corner="LeftTop"),
        )

    traction = rrb.Vertical(
        rrb.Grid(
            series_view(SPEED, "Speed: true vs theoretical"),
            series_view(SLIP, "Slip"),
            series_view(TRACTION, "Tractive force", [f"{TRACTION}/measured", f"{TRACTION}/model"]),
            series_view(f"{TRACTION}/residual", "Residual"),
            series_view(SINKAGE, "Predicted sinkage"),
            series_view(PRESSURE, "Contact vs terrain pressure"),
            grid_columns=2,
        ),
        rrb.StateTimelineView(origin=VERDICT, name="Mobility verdict"),
        row_shares=[4, 1],
        name="Traction",
    )
    diagnostics = rrb.Vertical(
        rrb.StateTimelineView(origin=FAULTS, name="Fault flags"),
        rrb.Horizontal(
            series_view(BUS_RATE, "Bus rates"),
            series_view(BUS_LOAD, "Bus load"),
            series_view(f"{TRACTION}/variability", "Variability"),
        ),
        rrb.TextLogView(origin=EVENTS, name="Events"),
        row_shares=[1, 2, 1],
        name="Faults & bus",
    )
    return rrb.Blueprint(
        rrb.Tabs(traction, diagnostics, active_tab=0),
        rrb.TimePanel(timeline=SIM_TIME),
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
    )
