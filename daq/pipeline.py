"""The logger's processing path, shared by the live logger and the offline analysis.

frames (columnar batches) -> DBC decode with reject counts (implausible pulse-count jumps included)
-> rolling-counter loss -> windows of
engineering values -> model comparison and identification -> sinks (MCAP, Rerun) and the summary.
The result depends only on the frames, not on how they were batched, so ``lgp30 analyze`` reproduces
a live run exactly. The identification's refits are made as their windows arrive and handed to the
sinks before those windows; with ``offload_refits`` (the live logger) they are made in a worker
process (:func:`daq.offload.single_worker`) instead, and each is handed to the sinks once it has
landed: with the next windows, while the bus is quiet (:meth:`Pipeline.poll`) or, at the latest, at
:meth:`Pipeline.finish`. The refits and the summary are the same either way.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from bridge.batch_decode import BatchDecoder, DecodedBatch
from bridge.counters import COUNTER_SIGNAL, CounterTracker, JumpFilter
from daq.busstats import BusSnapshots
from daq.calibration import Calibration
from daq.comparison import ModelComparison
from daq.identification import LiveIdentification, force_systematic, slip_sd
from daq.mobility import MeasuredMobility
from daq.offload import single_worker_or_none
from daq.records import FAULT_BITS, BusStatistics, FrameBatch, WindowBatch
from daq.summary import SummaryAccumulator
from daq.windows import WindowAccumulator
from model.identify import TractionFit


class Sink:
    """Where the pipeline's output goes (an MCAP recorder, a dashboard ...): the base of every sink.

    ``write_frames`` gets each batch with the pipeline's own decode of it (decoded once, shared by
    every sink); ``poll`` is called while no frames arrive, ``close`` once at the end. Each method
    here does nothing: a sink overrides those it uses.
    """

    #: whether the sink takes windows and bus snapshots interleaved in time order (a recording: its
    #: bytes then do not depend on how the frames were batched); if not, each batch's windows come in
    #: one call, then its snapshots (a sink that indexes by time itself, as Rerun does)
    interleaved: bool = True

    def write_frames(self, frames: FrameBatch, decoded: DecodedBatch) -> None:
        """Take a batch of frames.

        Parameters
        ----------
        frames : bridge.frames.FrameBatch
            The frames.
        decoded : bridge.batch_decode.DecodedBatch
            The pipeline's decode of them.
        """

    def write_windows(self, windows: WindowBatch) -> None:
        """Take windows of engineering values.

        Parameters
        ----------
        windows : daq.records.WindowBatch
            The windows, in time order.
        """

    def write_bus_stats(self, t_ns: int, stats: BusStatistics) -> None:
        """Take a snapshot of the bus statistics.

        Parameters
        ----------
        t_ns : int
            Its instant [ns of frame time].
        stats : bridge.frames.BusStatistics
            The totals of the frames stamped before it.
        """

    def write_event(self, t_ns: int, level: str, text: str) -> None:
        """Take a logger event.

        Parameters
        ----------
        t_ns : int
            Its time [ns].
        level : str
            Its level (``"WARN"`` ...).
        text : str
            What happened.
        """

    def write_identification(self, t_ns: int, fit: TractionFit) -> None:
        """Take a refit of the live identification.

        Parameters
        ----------
        t_ns : int
            End time of its last window [ns].
        fit : model.identify.TractionFit
            The fit.
        """

    def poll(self) -> None:
        """Flush what is due by time; called while no frames arrive."""

    def close(self) -> None:
        """Finish the output; called once at the end."""


def _fault_bits(rows: dict[str, np.ndarray], events: dict[str, np.ndarray], period_ns: int) -> np.ndarray:
    faults = np.zeros(rows["t_ns"].size, np.uint32)
    for name in (
        "bridge_overrange",
        "bridge_excitation",
        "bridge_shunt_cal",
        "pickup_unarmed",
        "stale_input",
    ):
        faults |= np.where(rows[name], FAULT_BITS[name], 0).astype(np.uint32)
    faults |= np.where(~rows["radar_valid"], FAULT_BITS["radar_invalid"], 0).astype(np.uint32)
    faults |= np.where(~rows["k3gn_ok"], FAULT_BITS["k3gn_comms"], 0).astype(np.uint32)
    ends = rows["t_ns"]
    for name, times in events.items():
        hit = np.searchsorted(times, ends, side="left") > np.searchsorted(
            times, ends - period_ns, side="left"
        )
        faults |= np.where(hit, FAULT_BITS[name], 0).astype(np.uint32)
    return faults


class Pipeline:
    """Frames in, windows and a summary out; see the module docstring.

    Parameters
    ----------
    calibration : daq.calibration.Calibration
        The logger's calibration.
    comparison : daq.comparison.ModelComparison
        The live comparison with the papers' model.
    sinks : sequence of Sink, optional
        Where the output goes.
    decoder : bridge.batch_decode.BatchDecoder, optional
        The DBC decoder (default: ``BatchDecoder()``).
    offload_refits : bool, optional
        Make the identification's refits in a worker process (the live logger: a refit's 10-70 ms
        would delay the windows behind it); it is shut down by :meth:`finish`.
    """

    def __init__(
        self,
        calibration: Calibration,
        comparison: ModelComparison,
        sinks: Sequence[Sink] = (),
        decoder: BatchDecoder | None = None,
        offload_refits: bool = False,
    ) -> None:
        self.calibration = calibration
        self.comparison = comparison
        self.sinks = list(sinks)
        self.decoder = decoder or BatchDecoder()
        self.stats = BusStatistics()
        self.counters = CounterTracker.from_database()
        self.jumps = JumpFilter.from_database()
        self.windows = WindowAccumulator(calibration)
        self.summary = SummaryAccumulator(calibration.period_s)
        self.mobility = MeasuredMobility(calibration.period_s, comparison.site.path_length_m)
        self._pool = single_worker_or_none("refits") if offload_refits else None
        self.identification = LiveIdentification(
            comparison.profile,
            comparison.contact,
            comparison.reading,
            slip_sd(calibration),
            force_systematic(),
            self._pool,
        )
        self._events: dict[str, list[np.ndarray]] = {"error_frames": [], "frames_lost": []}
        self._snapshots = BusSnapshots()
        self._last_window_end: int | None = None
        self._closed = False

    def process(self, frames: FrameBatch) -> WindowBatch | None:
        """Take one batch of frames.

        Parameters
        ----------
        frames : bridge.frames.FrameBatch
            The frames.

        Returns
        -------
        daq.records.WindowBatch or None
            The windows it closed, if any.
        """
        if len(frames) == 0:
            return None
        decoded = self.jumps.apply(self.decoder.decode(frames))
        decoded.add_to(self.stats)
        if decoded.error_frames:
            self._events["error_frames"].append(frames.t_ns[frames.is_error])
        lost = {}
        for name, message in decoded.messages.items():
            if len(message):
                lost[name] = self.counters.gaps(name, message.t_ns, message.signals[COUNTER_SIGNAL])
                self._events["frames_lost"].append(lost[name][0])
                self.windows.add(name, {"t_ns": message.t_ns, **message.signals})
        self.stats.lost = {k: v for k, v in self.counters.lost.items() if v}
        self.stats.unresolved = {k: v for k, v in self.counters.unresolved.items() if v}
        self._snapshots.add(frames, decoded, lost)
        for sink in self.sinks:
            sink.write_frames(frames, decoded)
        return self._finalise(self.windows.emit())

    def _finalise(self, rows: dict[str, np.ndarray] | None) -> WindowBatch | None:
        if rows is None or rows["t_ns"].size == 0:
            return None
        model = self.comparison.compare(rows)
        events = {k: np.sort(np.concatenate([np.zeros(0, np.int64), *v])) for k, v in self._events.items()}
        faults = _fault_bits(rows, events, self.calibration.period_ns)
        batch = WindowBatch(
            **{k: rows[k] for k in WindowBatch.column_names() if k in rows},
            **model,
            measured_verdict=self.mobility.classify(rows),
            faults=faults,
        )
        self.summary.add(batch)
        t_last = int(batch.t_ns[-1])
        # before the windows: an aligned recorder writes each refit in the group of the window it follows
        self._write_refits(self.identification.add(batch))
        self._write_in_time_order(batch, self._snapshots.due(batch.t_ns))
        self._last_window_end = t_last
        self._events = {k: [v[v >= t_last]] for k, v in events.items()}
        return batch

    def _write_refits(self, refits: list[tuple[int, TractionFit]]) -> None:
        for t_ns, fit in refits:
            for sink in self.sinks:
                sink.write_identification(t_ns, fit)

    def _write_in_time_order(self, batch: WindowBatch, snapshots: list[tuple[int, BusStatistics]]) -> None:
        """Windows and the bus snapshots taken at their ends: interleaved in time order for the
        :attr:`Sink.interleaved` sinks (so a recording's bytes do not depend on how the frames were
        batched), all the windows in one call and then the snapshots for the others."""
        interleaved = [sink for sink in self.sinks if sink.interleaved]
        for sink in self.sinks:
            if not sink.interleaved:
                sink.write_windows(batch)
                for t_ns, stats in snapshots:
                    sink.write_bus_stats(t_ns, stats)
        start = 0
        for t_ns, stats in [*snapshots, (None, None)]:
            stop = len(batch) if t_ns is None else int(np.searchsorted(batch.t_ns, t_ns, side="right"))
            if stop > start:
                part = batch.slice(start, stop)
                for sink in interleaved:
                    sink.write_windows(part)
            if t_ns is not None:
                for sink in interleaved:
                    sink.write_bus_stats(t_ns, stats)
            start = stop

    def event(self, t_ns: int, level: str, text: str) -> None:
        """Hand a logger event (e.g. a bus gap) to the sinks.

        Parameters
        ----------
        t_ns : int
            Its time [ns].
        level : str
            Its level (``"WARN"`` ...).
        text : str
            What happened.
        """
        for sink in self.sinks:
            sink.write_event(t_ns, level, text)

    def poll(self) -> None:
        """Hand the refits landed meanwhile to the sinks, and give time-based sinks a chance to flush.

        Called while no frames arrive.
        """
        self._write_refits(self.identification.landed())
        for sink in self.sinks:
            sink.poll()

    def finish(self, recording: str | None = None) -> dict:
        """Close the remaining windows, hand the refits still pending to the sinks, close them.

        Parameters
        ----------
        recording : str, optional
            The recording's file, for the summary.

        Returns
        -------
        dict
            The summary.
        """
        if not self._closed:
            self._closed = True
            try:
                self._finalise(self.windows.finish())
                self._write_refits(self.identification.wait())
                if self._last_window_end is not None:
                    final = self._snapshots.final()
                    final.queue_overflow = self.stats.queue_overflow
                    for sink in self.sinks:
                        sink.write_bus_stats(self._last_window_end, final)
            finally:  # a failed sink (disk full) must not leave the worker, or the other sinks, open
                if self._pool is not None:
                    self._pool.shutdown(cancel_futures=True)
                for sink in self.sinks:
                    sink.close()
        summary = self.summary.as_dict(
            self.stats,
            self.comparison.variability_pct,
            recording,
            self.mobility,
            self.comparison.run_mobility(),
            frames_late=self.windows.late,
        )
        return {**summary, "model_setup": self.comparison.setup(), **self.identification.summary()}
