"""The live Rerun dashboard of a traction run: one sink of the logger.

Every batch of windows is sent column-wise (``send_columns``): a fixed number of Rerun calls per
batch whatever its length, never one call per sample. Each recording has its own
``rr.RecordingStream``; the global one is never touched. Mode ``off`` creates nothing.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Sequence
from types import TracebackType

import numpy as np
import rerun as rr

from daq.dashboard import layout
from daq.dashboard.errors import DashboardError
from daq.dashboard.options import MODES
from daq.dashboard.plane import Plane
from daq.dashboard.readout import readout_markdown
from daq.dashboard.viewer import WebViewerServer, spawn_viewer
from daq.records import FAULT_BITS, K3GN_BLIND, VERDICTS, BusStatistics, WindowBatch
from model import parameters
from model.errors import ParameterError

#: Levels accepted by :meth:`Dashboard.log_event` (those of ``rr.TextLogLevel``).
LEVELS = ("TRACE", "DEBUG", "INFO", "WARN", "ERROR", "CRITICAL")

_VERDICT_LEVELS = {"mobile": "INFO", "at_risk": "WARN", "immobile": "ERROR", "unknown": "WARN"}
_NO_STATE = -1
_CURVE_COLORS = {"surveyed": layout.RED, "identified": layout.PURPLE}
_SCALARS = rr.Scalars.descriptor_scalars()

#: (t_ns, distance_mm) of the rows of a batch.
_Times = tuple[np.ndarray, np.ndarray]
#: (t_ns, text, level) of a text event.
_Event = tuple[int, str, str]


class Dashboard:
    """Rerun views of a run: speeds, slip, measured vs model force, sinkage, verdict, faults, bus.

    Parameters
    ----------
    mode : {"spawn", "save", "serve", "off"}
        ``"spawn"`` (a native viewer), ``"save"`` (an .rrd file at ``path``, headless), ``"serve"``
        (a gRPC server + web viewer on ``bind``; the URL is printed on stderr and kept in :attr:`url`)
        or ``"off"`` (nothing, zero cost).
    path : str or os.PathLike, optional
        The .rrd file of mode ``save``.
    application_id, recording_name : str, optional
        Rerun's names of the application and of this recording.
    bind : str, optional
        Address the ``serve`` mode listens on [IP]; 127.0.0.1 keeps it local.
    grpc_port, web_port : int, optional
        Ports of ``serve`` (0 = a free one); ``grpc_port`` is the viewer port of ``spawn``.
    limits : model.parameters.Limits, optional
        Mobility limits drawn as lines; default the papers' (:func:`model.parameters.limits`).
    window_s : float, optional
        Length of the plots' trailing time window [s].
    path_length_m : float, optional
        Length of the test path [m], for the progress read-out (None: not shown).

    Raises
    ------
    model.errors.ParameterError
        For a bad ``window_s`` or ``mode``, or mode ``save`` without ``path``.
    DashboardError
        If the .rrd file cannot be written or the viewer or server cannot be started.
    """

    def __init__(
        self,
        mode: str,
        path: str | os.PathLike[str] | None = None,
        *,
        application_id: str = "lgp30",
        recording_name: str = "lgp30 run",
        bind: str = "127.0.0.1",
        grpc_port: int = 9876,
        web_port: int = 9090,
        limits: parameters.Limits | None = None,
        window_s: float = layout.DEFAULT_WINDOW_S,
        path_length_m: float | None = None,
    ) -> None:
        if not (np.isfinite(window_s) and window_s > 0):
            raise ParameterError(f"--rerun-window: must be a number of seconds > 0, got {window_s!r}")
        if mode not in MODES:
            raise ParameterError(f"--rerun: unknown mode {mode!r} (expected one of {', '.join(MODES)})")
        if mode == "save" and not path:
            raise ParameterError(f"--rerun save: needs a PATH for the .rrd file, got {path!r}")
        self.mode = mode
        self.path = None if path is None else os.fspath(path)
        self.url: str | None = None
        self._server: WebViewerServer | None = None
        self._rec: rr.RecordingStream | None = None
        self._last_state: dict[str, int] = {}
        self._last_distance_mm = 0
        self._last_bus: tuple[int, np.ndarray] | None = None
        self._limit_lines = layout.limit_lines(limits or parameters.limits())
        self._path_length_m = path_length_m
        self._plane = Plane()
        if mode == "off":
            return
        rec = rr.RecordingStream(application_id)
        blueprint = layout.blueprint(window_s)
        if mode == "save":
            try:
                rec.save(self.path, default_blueprint=blueprint)
            except RuntimeError as exc:  # the SDK reports an unwritable path as a RuntimeError
                raise DashboardError(f"--rerun save: cannot write {self.path!r}: {exc}") from None
        elif mode == "spawn":
            spawn_viewer(rec, blueprint, port=grpc_port)
        else:
            self._server = WebViewerServer(bind, grpc_port=grpc_port, web_port=web_port)
            rec.connect_grpc(self._server.grpc_url, default_blueprint=blueprint)
            self.url = self._server.web_url
            print(f"rerun: dashboard at {self.url} (native: rerun {self._server.grpc_url})", file=sys.stderr)
        rec.send_recording_name(recording_name)
        self._rec = rec
        self._log_styles(rec)

    # -- static styles ------------------------------------------------------------------------

    def _log_styles(self, rec: rr.RecordingStream) -> None:
        for series in layout.WINDOW_SERIES:
            style = rr.SeriesLines(names=series.label, colors=series.color, widths=series.width)
            rec.log(series.entity, style, static=True)
        for line in self._limit_lines:
            rec.log(line.entity, rr.SeriesLines(names=line.label, colors=line.color, widths=1.0), static=True)
        rates = layout.BUS_RATES.values()
        rate_style = rr.SeriesLines(names=[n for n, _ in rates], colors=[c for _, c in rates])
        rec.log(layout.BUS_RATE, rate_style, static=True)
        rec.log(layout.BUS_LOAD, rr.SeriesLines(names="bus load [-]", colors=layout.BLUE), static=True)
        verdicts = rr.StateConfiguration(values=VERDICTS, colors=[layout.VERDICT_COLORS[v] for v in VERDICTS])
        rec.log(layout.VERDICT, verdicts, static=True)
        rec.log(layout.MEASURED_VERDICT, verdicts, static=True)
        checks = rr.StateConfiguration(values=layout.CHECK_STATES, colors=[layout.GREEN, layout.RED])
        for name in layout.CHECK_COLUMNS:
            rec.log(f"{layout.CHECKS}/{name}", checks, static=True)
        faults = rr.StateConfiguration(values=[layout.FAULT_ACTIVE], colors=[layout.RED])
        for name in FAULT_BITS:
            rec.log(f"{layout.FAULTS}/{name}", faults, static=True)
        rec.log(layout.FAULT_PERIODS, faults, static=True)
        self._log_plane_frame(rec)
        measured = rr.Points2D.from_fields(colors=layout.BLUE, radii=rr.Radius.ui_points(2.5))
        rec.log(f"{layout.PLANE}/measured", measured, static=True)

    def _log_plane_frame(self, rec: rr.RecordingStream) -> None:
        grid = rr.LineStrips2D(self._plane.frame(), colors=(200, 200, 200), radii=rr.Radius.ui_points(0.5))
        rec.log(f"{layout.PLANE}/axes", grid, static=True)
        points, labels = self._plane.tick_labels()
        ticks = rr.Points2D(points, labels=labels, show_labels=True, colors=(90, 90, 90), radii=0.1)
        rec.log(f"{layout.PLANE}/ticks", ticks, static=True)

    def log_model_curve(self, slip: np.ndarray, force_n: np.ndarray, *, which: str = "surveyed") -> None:
        """Draw a model traction-slip curve on the plane.

        Parameters
        ----------
        slip : numpy.ndarray
            Slips [-], 1-D.
        force_n : numpy.ndarray
            Tractive force [N], same length.
        which : {"surveyed", "identified"}, optional
            ``"surveyed"`` (the model on the site's surveyed terrain, red; it also sets the plane's force
            scale) or ``"identified"`` (the model with parameters identified from the run, purple).

        Raises
        ------
        model.errors.ParameterError
            For arrays not 1-D of equal length, or an unknown ``which``.
        """
        slip, force = np.asarray(slip, dtype=float), np.asarray(force_n, dtype=float)
        if slip.ndim != 1 or slip.shape != force.shape:
            raise ParameterError(
                "log_model_curve: slip and force_n must be 1-D of equal length, "
                f"got shapes {slip.shape} and {force.shape}"
            )
        if which not in _CURVE_COLORS:
            raise ParameterError(
                f"log_model_curve: which must be one of {', '.join(_CURVE_COLORS)}, got {which!r}"
            )
        if self._rec is None:
            return
        if which == "surveyed":
            self._plane = Plane.for_curve(force)
            self._log_plane_frame(self._rec)
        strip = rr.LineStrips2D(
            [self._plane.positions(slip, force)], colors=_CURVE_COLORS[which], radii=rr.Radius.ui_points(1.5)
        )
        self._rec.log(f"{layout.PLANE}/model_{which}", strip, static=True)

    # -- windows ------------------------------------------------------------------------------

    def log_windows(self, batch: WindowBatch) -> None:
        """Log a batch of windows on the ``sim_time`` and ``distance_mm`` timelines.

        Invalid rows (``*_valid`` False or a non-finite value) are gaps in their series; verdict,
        checks and fault flags are logged where they change, with an event per change.

        Parameters
        ----------
        batch : daq.records.WindowBatch
            The windows.
        """
        rec = self._rec
        if rec is None or len(batch) == 0:
            return
        t_ns = np.asarray(batch.t_ns, dtype=np.int64)
        distance_mm = self._distance_mm(np.asarray(batch.distance_m, dtype=float))
        indexes = _indexes(t_ns, distance_mm)
        for series in layout.WINDOW_SERIES:
            values = np.asarray(getattr(batch, series.column), dtype=float) * series.scale
            keep = np.isfinite(values)
            if series.valid is not None:
                keep &= np.asarray(getattr(batch, series.valid), dtype=bool)
            if series.column == "k3gn_display":  # a gap, not 0, while the radar or the meter is out
                keep &= (np.asarray(batch.faults, dtype=np.uint32) & K3GN_BLIND) == 0
            _send_scalars(rec, series.entity, indexes, values, keep)
        for line in self._limit_lines:
            rec.send_columns(line.entity, indexes, [_scalar_column(np.full(len(batch), line.value))])

        self._log_plane_points(rec, batch, indexes)
        self._log_readout(rec, batch, _indexes(t_ns[-1:], distance_mm[-1:]))
        at = (t_ns, distance_mm)
        events = self._log_verdict(rec, batch, at) + self._log_checks(rec, batch, at)
        self._send_events(sorted(events + self._log_faults(rec, batch, at)))

    def _log_plane_points(self, rec: rr.RecordingStream, batch: WindowBatch, indexes: list) -> None:
        slip = np.asarray(batch.slip, dtype=float)
        force = np.asarray(batch.tractive_force_n, dtype=float)
        keep = np.asarray(batch.force_valid, bool) & np.asarray(batch.slip_valid, bool)
        keep &= np.isfinite(slip) & np.isfinite(force)
        columns = rr.Points2D.columns(positions=self._plane.positions(slip[keep], force[keep]))
        rec.send_columns(f"{layout.PLANE}/measured", indexes, columns.partition(keep.astype(np.int32)))

    def _log_readout(self, rec: rr.RecordingStream, batch: WindowBatch, indexes: list) -> None:
        """The current values as one markdown document at ``indexes`` (the batch's last window)."""
        text = readout_markdown(batch, self._path_length_m)
        document = rr.TextDocument.columns(text=[text], media_type=["text/markdown"])
        rec.send_columns(layout.READOUT, indexes, document)

    def _log_verdict(self, rec: rr.RecordingStream, batch: WindowBatch, at: _Times) -> list[_Event]:
        """The model's and the measured verdict lanes, with an event per change."""
        events = []
        for entity, column, prefix in (
            (layout.VERDICT, batch.verdict, "verdict"),
            (layout.MEASURED_VERDICT, batch.measured_verdict, "measured verdict"),
        ):
            codes = np.asarray(column, dtype=np.int64)
            codes = np.where((codes >= 0) & (codes < len(VERDICTS)), codes, VERDICTS.index("unknown"))
            changes = self._send_changes(rec, entity, codes, VERDICTS, at)
            events += [(t, f"{prefix}: {VERDICTS[c]}", _VERDICT_LEVELS[VERDICTS[c]]) for t, _, c in changes]
        return events

    def _log_checks(self, rec: rr.RecordingStream, batch: WindowBatch, at: _Times) -> list[_Event]:
        events = []
        for name, column in layout.CHECK_COLUMNS.items():
            exceeded = (~np.asarray(getattr(batch, column), dtype=bool)).astype(np.int64)
            changes = self._send_changes(rec, f"{layout.CHECKS}/{name}", exceeded, layout.CHECK_STATES, at)
            for t, before, code in changes:
                if code:
                    events.append((t, f"{name} limit exceeded", "WARN"))
                elif before != _NO_STATE:
                    events.append((t, f"{name} back within its limit", "INFO"))
        return events

    def _log_faults(self, rec: rr.RecordingStream, batch: WindowBatch, at: _Times) -> list[_Event]:
        events = []
        bits = np.asarray(batch.faults, dtype=np.uint32)
        for name, mask in FAULT_BITS.items():
            active = ((bits & mask) != 0).astype(np.int64)
            states = ("", layout.FAULT_ACTIVE)
            for t, before, code in self._send_changes(rec, f"{layout.FAULTS}/{name}", active, states, at):
                if code or before != _NO_STATE:
                    events.append(
                        (t, f"fault {name} {'active' if code else 'cleared'}", "WARN" if code else "INFO")
                    )
        any_fault = (bits != 0).astype(np.int64)  # one lane next to the verdict: the fault periods
        self._send_changes(rec, layout.FAULT_PERIODS, any_fault, ("", layout.FAULT_ACTIVE), at)
        return events

    def _distance_mm(self, distance_m: np.ndarray) -> np.ndarray:
        """Distance [mm] as integers; a non-finite distance repeats the last finite one."""
        finite = np.isfinite(distance_m)
        mm = np.where(finite, np.round(np.where(finite, distance_m, 0.0) * 1000.0), 0.0).astype(np.int64)
        if not finite.all():
            last_finite = np.maximum.accumulate(np.where(finite, np.arange(len(mm)), -1))
            mm = np.where(last_finite >= 0, mm[np.maximum(last_finite, 0)], self._last_distance_mm)
        self._last_distance_mm = int(mm[-1])
        return mm

    def _send_changes(
        self, rec: rr.RecordingStream, entity: str, codes: np.ndarray, states: Sequence[str], at: _Times
    ) -> list[tuple[int, int, int]]:
        """Send ``states[code]`` where ``codes`` changes; returns (t_ns, previous code, code) per change."""
        t_ns, distance_mm = at
        previous = np.concatenate(([self._last_state.get(entity, _NO_STATE)], codes[:-1]))
        rows = np.flatnonzero(codes != previous)
        self._last_state[entity] = int(codes[-1])
        if rows.size == 0:
            return []
        names = np.asarray(states, dtype=object)[codes[rows]].tolist()
        rec.send_columns(entity, _indexes(t_ns[rows], distance_mm[rows]), rr.StateChange.columns(state=names))
        return list(zip(t_ns[rows].tolist(), previous[rows].tolist(), codes[rows].tolist(), strict=True))

    # -- raw signals, bus statistics, events --------------------------------------------------

    def log_signal(self, entity: str, t_ns: np.ndarray, values: np.ndarray) -> None:
        """Log a high-rate raw signal (e.g. 1 kHz hub torque) in one call, on ``sim_time`` only.

        Parameters
        ----------
        entity : str
            Entity path, e.g. ``/signals/hub_torque``.
        t_ns : numpy.ndarray
            Times [ns], 1-D.
        values : numpy.ndarray
            Samples (SI units), same length; non-finite samples are gaps.

        Raises
        ------
        model.errors.ParameterError
            For arrays not 1-D of equal length.
        """
        t = np.asarray(t_ns)
        v = np.asarray(values, dtype=float)
        if t.ndim != 1 or v.shape != t.shape:
            raise ParameterError(
                f"log_signal {entity!r}: t_ns and values must be 1-D of equal length, "
                f"got shapes {t.shape} and {v.shape}"
            )
        if self._rec is None or t.size == 0:
            return
        index = [rr.TimeColumn(layout.SIM_TIME, duration=t.astype(np.int64).astype("timedelta64[ns]"))]
        _send_scalars(self._rec, entity, index, v, np.isfinite(v))

    def log_bus_stats(self, t_ns: int, stats: BusStatistics, *, bus_load: float | None = None) -> None:
        """Log the bus rates [frames/s] since the previous call, and ``bus_load`` [fraction] if given.

        The first call only sets the baseline of the rates. Rates: received, decoded, lost (rolling
        counter gaps), rejected, error frames, queue overflows.

        Parameters
        ----------
        t_ns : int
            Time of the statistics [ns].
        stats : bridge.frames.BusStatistics
            The running totals.
        bus_load : float, optional
            Bus load [fraction].
        """
        if self._rec is None:
            return
        counts = np.array(
            [
                stats.received,
                stats.decoded,
                stats.lost_total,
                stats.rejected_total,
                stats.error_frames,
                stats.queue_overflow,
            ],
            dtype=float,
        )
        index = [rr.TimeColumn(layout.SIM_TIME, duration=np.array([t_ns], dtype="timedelta64[ns]"))]
        if self._last_bus is not None and t_ns > self._last_bus[0]:
            rates = (counts - self._last_bus[1]) / ((t_ns - self._last_bus[0]) * 1e-9)
            self._rec.send_columns(
                layout.BUS_RATE, index, rr.Scalars.columns(scalars=rates).partition([len(rates)])
            )
        self._last_bus = (int(t_ns), counts)
        if bus_load is not None:
            self._rec.send_columns(layout.BUS_LOAD, index, rr.Scalars.columns(scalars=[float(bus_load)]))

    def log_event(self, t_ns: int, text: str, level: str = "INFO") -> None:
        """Log a text event (a fault, a stuck vehicle, an operator note) at ``t_ns`` [ns].

        Parameters
        ----------
        t_ns : int
            Time of the event [ns].
        text : str
            What happened.
        level : str, optional
            One of :data:`LEVELS` (case-insensitive).

        Raises
        ------
        model.errors.ParameterError
            For an unknown level.
        """
        upper = level.upper()
        if upper not in LEVELS:
            raise ParameterError(f"log_event: unknown level {level!r} (expected one of {', '.join(LEVELS)})")
        self._send_events([(int(t_ns), text, upper)])

    def _send_events(self, events: Sequence[_Event]) -> None:
        if self._rec is None or not events:
            return
        t_ns, texts, levels = zip(*events, strict=True)
        index = [rr.TimeColumn(layout.SIM_TIME, duration=np.array(t_ns, dtype="timedelta64[ns]"))]
        self._rec.send_columns(layout.EVENTS, index, rr.TextLog.columns(text=texts, level=levels))

    # -- life cycle ---------------------------------------------------------------------------

    def close(self) -> None:
        """Flush and disconnect (an .rrd file gets its footer), stop a server; idempotent.

        Raises
        ------
        daq.dashboard.DashboardError
            If what was logged could not all be written or sent (a full disk under ``save``).
        """
        rec, self._rec = self._rec, None
        try:
            if rec is not None:
                try:
                    rec.flush()
                finally:
                    rec.disconnect()
        except RuntimeError as exc:  # the SDK's word for a failed sink (its file writer stopped)
            target = f"cannot write {self.path!r} to its end" if self.mode == "save" else "stopped"
            why = f"{exc} (the SDK's log above says why)"
            raise DashboardError(f"--rerun {self.mode}: {target}: {why}") from None
        finally:
            if self._server is not None:
                self._server.close()
                self._server = None

    def __enter__(self) -> Dashboard:
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()


def _indexes(t_ns: np.ndarray, distance_mm: np.ndarray) -> list[rr.TimeColumn]:
    return [
        rr.TimeColumn(layout.SIM_TIME, duration=t_ns.astype("timedelta64[ns]")),
        rr.TimeColumn(layout.DISTANCE, sequence=distance_mm),
    ]


def _scalar_column(values: np.ndarray, lengths: np.ndarray | None = None) -> rr.ComponentColumn:
    """The column ``rr.Scalars.columns(scalars=values).partition(lengths)`` holds (default one value
    per row), built directly: the archetype's generic path costs ~3x more per call, and the
    dashboard makes about 15 such calls per batch of windows."""
    return rr.ComponentColumn(_SCALARS, rr.components.ScalarBatch(values), lengths=lengths)


def _send_scalars(
    rec: rr.RecordingStream, entity: str, indexes: list[rr.TimeColumn], values: np.ndarray, keep: np.ndarray
) -> None:
    """One ``send_columns`` call; rows not kept are empty (a gap in the plot, not a zero)."""
    rec.send_columns(entity, indexes, [_scalar_column(values[keep], keep.astype(np.int32))])
