"""Adapters from the pipeline's :class:`daq.pipeline.Sink` calls to the Rerun dashboard and MCAP."""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from bridge.batch_decode import DecodedBatch, DecodedMessage
from bridge.busload import frame_bits
from bridge.dbc import bitrate
from bridge.frames import BusStatistics, FrameBatch
from daq.curves import CURVE_SLIPS
from daq.dashboard.errors import DashboardError
from daq.identification import fitted_curve
from daq.mcapio.errors import RecordingError
from daq.pipeline import Sink
from daq.records import WindowBatch
from model.identify import TractionFit

if TYPE_CHECKING:
    from daq.dashboard import Dashboard
    from daq.dashboard.process import DashboardProcess
    from daq.mcapio import Recorder

_BITS_PER_DLC = np.array([frame_bits(d) for d in range(9)], np.int64)
#: entity of the raw 1 kHz bridge signal
BRIDGE_SIGNAL = "/signals/bridge_counts"


class DashboardSink(Sink):
    """Feeds a dashboard (in this process or its own): windows, the 1 kHz bridge signal, bus
    statistics and bus load.

    Times on the dashboard's ``sim_time`` timeline start at the run's first frame. The bridge signal
    is sent in pieces of at least ``signal_batch_ns`` of frame time (and whatever is left when the
    bus goes quiet or the sink closes): one Rerun call per piece, not one per small live batch.

    Parameters
    ----------
    dashboard : daq.dashboard.Dashboard or daq.dashboard.process.DashboardProcess
        The dashboard.
    signal_batch_ns : int, optional
        Least frame time per piece of the bridge signal [ns].

    Attributes
    ----------
    failure : daq.dashboard.DashboardError or None
        Why the dashboard's output could not all be written or sent, found when it closed.
    """

    #: Rerun indexes by time itself: a batch's windows go in one call (one send per entity, not one
    #: per second of frame time between bus snapshots)
    interleaved = False

    def __init__(self, dashboard: Dashboard | DashboardProcess, signal_batch_ns: int = 100_000_000) -> None:
        self.dashboard = dashboard
        self.signal_batch_ns = signal_batch_ns
        self._signal: list[tuple[np.ndarray, np.ndarray]] = []
        self._t0: int | None = None
        self._bits = 0
        self._last_stats_t: int | None = None
        self._bitrate = bitrate()
        self.failure: DashboardError | None = None

    def _rel(self, t_ns: np.ndarray) -> np.ndarray:
        return t_ns - (self._t0 or 0)

    def write_frames(self, frames: FrameBatch, decoded: DecodedBatch) -> None:
        """Count the frames' bits for the bus load and collect the bridge signal.

        Parameters
        ----------
        frames : bridge.frames.FrameBatch
            The frames.
        decoded : bridge.batch_decode.DecodedBatch
            The pipeline's decode of them.
        """
        if len(frames) and self._t0 is None:
            self._t0 = int(frames.t_ns.min())
        self._bits += int(_BITS_PER_DLC[np.minimum(frames.dlc, 8)].sum())
        bridge = decoded.messages.get("TorqueBridge")
        if bridge is not None and len(bridge):
            self._signal.append((bridge.t_ns, bridge.signals["BridgeCounts"]))
            if int(bridge.t_ns[-1]) - int(self._signal[0][0][0]) >= self.signal_batch_ns:
                self._send_signal()

    def _send_signal(self) -> None:
        if self._signal:
            t_ns = np.concatenate([t for t, _ in self._signal])
            counts = np.concatenate([c for _, c in self._signal])
            self._signal = []
            self.dashboard.log_signal(BRIDGE_SIGNAL, self._rel(t_ns), counts)

    def write_windows(self, windows: WindowBatch) -> None:
        """Log windows on the dashboard.

        Parameters
        ----------
        windows : daq.records.WindowBatch
            The windows.
        """
        self.dashboard.log_windows(dataclasses.replace(windows, t_ns=self._rel(windows.t_ns)))

    def write_bus_stats(self, t_ns: int, stats: BusStatistics) -> None:
        """Log a snapshot of the bus statistics, with the bus load since the previous one.

        Parameters
        ----------
        t_ns : int
            Its instant [ns of frame time].
        stats : bridge.frames.BusStatistics
            The totals.
        """
        load = None
        if self._last_stats_t is not None and t_ns > self._last_stats_t:
            load = self._bits / ((t_ns - self._last_stats_t) / 1e9) / self._bitrate
        if self._last_stats_t is None or load is not None:
            self._last_stats_t, self._bits = t_ns, 0
        self.dashboard.log_bus_stats(int(self._rel(np.int64(t_ns))), stats, bus_load=load)

    def write_event(self, t_ns: int, level: str, text: str) -> None:
        """Log a logger event.

        Parameters
        ----------
        t_ns : int
            Its time [ns].
        level : str
            Its level.
        text : str
            What happened.
        """
        self.dashboard.log_event(int(self._rel(np.int64(t_ns))), text, level)

    def write_identification(self, t_ns: int, fit: TractionFit) -> None:
        """Each refit redraws the best-fit curve beside the surveyed one on the traction-slip plane.

        Parameters
        ----------
        t_ns : int
            End time of the refit's last window [ns].
        fit : model.identify.TractionFit
            The refit.
        """
        if fit.identified:
            force = fitted_curve(CURVE_SLIPS, fit.as_dict())
            self.dashboard.log_model_curve(CURVE_SLIPS, force, which="identified")

    def poll(self) -> None:
        """The bus is quiet: send the rest of the bridge signal."""
        self._send_signal()

    def close(self) -> None:
        """Send the rest of the bridge signal and close the dashboard; a failure to write it goes to
        :attr:`failure` (the run still gets its summary)."""
        self._send_signal()
        try:
            self.dashboard.close()
        except DashboardError as exc:
            self.failure = exc


class RecorderSink(Sink):
    """The pipeline's output into an MCAP :class:`~daq.mcapio.Recorder`.

    ``aligned`` (offline and fast runs): frames, windows and bus statistics are handed to the recorder
    in groups of whole periods (0.5 s) of frame time, always in the same order, each group written
    out as chunks of its own, so that the file's bytes depend only on the frames, not on how they
    were batched, and a killed run loses at most about one period. Live recording (its chunks close
    by wall clock anyway) hands them over as they come, or with ``gather_s`` gathered for that long
    by wall clock (and whenever the bus goes quiet) and then in one call per kind: a call's cost is
    mostly fixed, so the live logger's thread then spends a few times less on the recording at a
    high frame rate, and a killed run loses at most ``gather_s`` more.

    A failed write (disk full) stops the recording, not the logger: the error is kept in
    :attr:`failure` (what was written stays readable) and the run goes on to its summary.

    Parameters
    ----------
    recorder : daq.mcapio.Recorder
        The MCAP recorder.
    aligned : bool, optional
        Hand the output over in groups of whole periods (offline and fast runs).
    period_ns : int, optional
        The period of the groups [ns of frame time].
    gather_s : float, optional
        Live (not ``aligned``): how long to gather the output before handing it over [s of
        ``clock``]; 0 hands each call straight over.
    clock : callable, optional
        The wall clock of ``gather_s`` [ns].
    """

    def __init__(
        self,
        recorder: Recorder,
        *,
        aligned: bool = False,
        period_ns: int = 500_000_000,
        gather_s: float = 0.0,
        clock: Callable[[], int] = time.monotonic_ns,
    ) -> None:
        self.recorder = recorder
        self.aligned = aligned
        self.period_ns = period_ns
        self._gather_ns = 0 if aligned else round(gather_s * 1e9)
        self._clock = clock
        self._gathered_at: int | None = None
        self._frames: list[_DecodedFrames] = []
        self._windows: list[WindowBatch] = []
        self._stats: list[tuple[int, BusStatistics]] = []
        self._fits: list[tuple[int, TractionFit]] = []
        self._boundary: int | None = None
        #: the error that stopped the recording, None while it records
        self.failure: RecordingError | None = None

    def _record(self, write: Callable[..., None], *args: object) -> None:
        """``write(*args)`` unless the recording has stopped; a RecordingError stops it."""
        if self.failure is None:
            try:
                write(*args)
            except RecordingError as exc:
                self.failure = exc
                self._frames, self._windows, self._stats = [], [], []

    def write_frames(self, frames: FrameBatch, decoded: DecodedBatch) -> None:
        """Frames and the pipeline's decoded messages (the recorder does not decode them again).

        Parameters
        ----------
        frames : bridge.frames.FrameBatch
            The frames.
        decoded : bridge.batch_decode.DecodedBatch
            The pipeline's decode of them.
        """
        if self._gather_ns:
            if len(frames) and self.failure is None:
                self._frames.append(_DecodedFrames(frames, decoded.messages))
                self._hand_over_if_due()
        elif not self.aligned:
            self._record(self.recorder.write_frames, frames, decoded.messages)
        elif len(frames) and self.failure is None:
            self._frames.append(_DecodedFrames(frames, decoded.messages))
            if self._boundary is None:
                self._boundary = (int(frames.t_ns[0]) // self.period_ns + 1) * self.period_ns

    def write_windows(self, windows: WindowBatch) -> None:
        """Record windows (aligned: the groups they complete).

        Parameters
        ----------
        windows : daq.records.WindowBatch
            The windows.
        """
        if self._gather_ns:
            self._windows.append(windows)
            self._hand_over_if_due()
            return
        if not self.aligned:
            self._record(self.recorder.write_windows, windows)
            return
        self._windows.append(windows)
        while self._boundary is not None and len(windows) and int(windows.t_ns[-1]) >= self._boundary:
            self._write_group(self._boundary)
            self._boundary += self.period_ns

    def write_bus_stats(self, t_ns: int, stats: BusStatistics) -> None:
        """Record a snapshot of the bus statistics (aligned: with its group).

        Parameters
        ----------
        t_ns : int
            Its instant [ns of frame time].
        stats : bridge.frames.BusStatistics
            The totals.
        """
        if self.aligned or self._gather_ns:
            self._stats.append((t_ns, stats))
        else:
            self._record(self.recorder.write_bus_statistics, t_ns, stats)

    def write_event(self, t_ns: int, level: str, text: str) -> None:
        """Events (live only: bus gaps) go straight to the recorder.

        Parameters
        ----------
        t_ns : int
            Its time [ns].
        level : str
            Its level.
        text : str
            What happened.
        """
        self._record(self.recorder.write_event, t_ns, level, text)

    def write_identification(self, t_ns: int, fit: TractionFit) -> None:
        """Record a refit of the live identification (aligned: with its group).

        Parameters
        ----------
        t_ns : int
            End time of the refit's last window [ns].
        fit : model.identify.TractionFit
            The refit.
        """
        if self.aligned or self._gather_ns:
            self._fits.append((t_ns, fit))
        else:
            self._record(self.recorder.write_identification, t_ns, fit)

    def _hand_over_if_due(self) -> None:
        """Gathering: start the clock at the first item, hand all over once ``gather_s`` has passed."""
        now = self._clock()
        if self._gathered_at is None:
            self._gathered_at = now
        elif now - self._gathered_at >= self._gather_ns:
            self._hand_over()

    def _hand_over(self) -> None:
        """Gathering: hand everything gathered to the recorder (its chunks close by its own clock)."""
        self._write_group(None, close_chunks=False)
        self._gathered_at = None

    def _write_group(self, boundary: int | None, close_chunks: bool = True) -> None:
        """Frames before ``boundary``, windows ending at or before it, then the statistics (None: all);
        then the recorder writes its open chunks out, unless not ``close_chunks``."""
        frames, self._frames = _split(self._frames, boundary, "left")
        if frames:  # one call per group: the decoded records' order then depends on the frames only
            group = _DecodedFrames.concat(frames)
            self._record(self.recorder.write_frames, group.frames, group.messages)
        windows, self._windows = _split(self._windows, boundary, "right")
        if windows:
            self._record(self.recorder.write_windows, WindowBatch.concat(windows))
        due = [s for s in self._stats if boundary is None or s[0] <= boundary]
        self._stats = self._stats[len(due) :]
        for t_ns, stats in due:
            self._record(self.recorder.write_bus_statistics, t_ns, stats)
        fits = [f for f in self._fits if boundary is None or f[0] <= boundary]
        self._fits = self._fits[len(fits) :]
        for t_ns, fit in fits:
            self._record(self.recorder.write_identification, t_ns, fit)
        if close_chunks:
            self._record(self.recorder.write_chunks)

    def poll(self) -> None:
        """The bus is quiet: hand over what was gathered; let the recorder write its current chunk if
        it is due."""
        if self._gather_ns:
            self._hand_over()
        self._record(self.recorder.poll)

    def close(self) -> None:
        """Write what is left (aligned, gathered) and close the recording (after a failure: only the
        file)."""
        if self.aligned:
            self._write_group(None)
        elif self._gather_ns:
            self._hand_over()
        if self.failure is None:
            self._record(self.recorder.close)
        else:
            self.recorder.close()  # after a failure: closes the file, writes nothing


@dataclasses.dataclass(frozen=True)
class _DecodedFrames:
    """A frame batch with its decoded messages, cut and joined together (for the aligned groups)."""

    frames: FrameBatch
    messages: dict[str, DecodedMessage]

    @property
    def t_ns(self) -> np.ndarray:
        return self.frames.t_ns

    def __len__(self) -> int:
        return len(self.frames)

    def slice(self, start: int, stop: int) -> _DecodedFrames:
        messages = {name: m.rows_in(start, stop) for name, m in self.messages.items()}
        return _DecodedFrames(self.frames.slice(start, stop), messages)

    @staticmethod
    def concat(parts: list[_DecodedFrames]) -> _DecodedFrames:
        offsets = np.cumsum([0, *(len(p) for p in parts[:-1])]).tolist()
        messages = {
            name: DecodedMessage.concat([(p.messages[name], o) for p, o in zip(parts, offsets, strict=True)])
            for name in parts[0].messages
        }
        return _DecodedFrames(FrameBatch.concat([p.frames for p in parts]), messages)


def _split(batches: list, boundary: int | None, side: str) -> tuple[list, list]:
    """Batches (frames or windows, time-ordered) cut at ``boundary``: rows before it, rows from it on.

    ``side="left"`` puts rows at ``boundary`` after the cut (frames), ``"right"`` before it (windows,
    stamped at their end).
    """
    if boundary is None:
        return batches, []
    before, after = [], []
    for batch in batches:
        cut = int(np.searchsorted(batch.t_ns, boundary, side=side))
        if cut:
            before.append(batch.slice(0, cut))
        if cut < len(batch):
            after.append(batch.slice(cut, len(batch)))
    return before, after
