"""Bus statistics as of fixed instants of frame time, so that live and offline give the same records.

The pipeline's running totals depend on how frames were batched; these snapshots do not: each counts
the frames stamped before its instant (every second of frame time, and at the end of the run).
"""

from __future__ import annotations

import numpy as np

from bridge.batch_decode import REJECT_REASONS, DecodedBatch
from bridge.frames import BusStatistics, FrameBatch

#: a snapshot every this much frame time [ns]
SNAPSHOT_PERIOD_NS = 1_000_000_000


class BusSnapshots:
    """Per-frame outcomes waiting for their snapshot, and the totals of those already counted."""

    def __init__(self) -> None:
        self.counted = BusStatistics()
        self._t = np.zeros(0, np.int64)
        self._status = np.zeros(0, np.uint8)
        self._error = np.zeros(0, bool)
        self._lost: list[tuple[np.ndarray, np.ndarray, str]] = []

    def add(
        self, frames: FrameBatch, decoded: DecodedBatch, lost: dict[str, tuple[np.ndarray, np.ndarray]]
    ) -> None:
        """Queue a batch's outcomes.

        Parameters
        ----------
        frames : bridge.frames.FrameBatch
            The batch's frames.
        decoded : bridge.batch_decode.DecodedBatch
            The batch's decoding outcomes, one per frame.
        lost : dict of str to tuple of numpy.ndarray
            Maps a message to (times of its lossy gaps [ns], frames lost).
        """
        self._t = np.concatenate((self._t, frames.t_ns))
        self._status = np.concatenate((self._status, decoded.status))
        self._error = np.concatenate((self._error, frames.is_error))
        self._lost.extend((t, n, name) for name, (t, n) in lost.items() if t.size)

    def _snapshots(self, ends: list[int | None]) -> list[BusStatistics]:
        """Totals of the frames stamped before each of the ascending ``ends`` (None: all), in one pass."""
        t, status, error = self._t, self._status, self._error
        if t.size > 1 and not bool(np.all(t[:-1] <= t[1:])):  # frames usually come in time order
            order = np.argsort(t, kind="stable")
            t, status, error = t[order], status[order], error[order]
        # cumulative counts only at the ends' positions: per-outcome counts of each stretch between them
        at = [t.size if end is None else int(np.searchsorted(t, end, side="left")) for end in ends]
        codes, errors = {}, {}
        running, running_errors, previous = np.zeros(len(REJECT_REASONS) + 1, np.int64), 0, 0
        for k in sorted(set(at)):
            running = running + np.bincount(status[previous:k], minlength=len(REJECT_REASONS) + 1)
            running_errors += int(np.count_nonzero(error[previous:k]))
            codes[k], errors[k], previous = running, running_errors, k
        lost = {}
        for name in {name for _, _, name in self._lost}:
            times = np.concatenate([lt for lt, _, n in self._lost if n == name])
            counts = np.concatenate([ln for _, ln, n in self._lost if n == name])
            by_time = np.argsort(times, kind="stable")
            lost[name] = (times[by_time], np.concatenate(([0], np.cumsum(counts[by_time]))))
        base, out = self.counted, []
        for end, k in zip(ends, at, strict=True):
            total_lost = dict(base.lost)
            for name, (times, cum) in lost.items():
                got = int(cum[times.size if end is None else int(np.searchsorted(times, end, side="left"))])
                if got:
                    total_lost[name] = total_lost.get(name, 0) + got
            out.append(
                BusStatistics(
                    received=base.received + k,
                    decoded=base.decoded + int(codes[k][0]),
                    rejected={
                        r: base.rejected.get(r, 0) + int(codes[k][i + 1])
                        for i, r in enumerate(REJECT_REASONS)
                    },
                    lost=total_lost,
                    error_frames=base.error_frames + int(errors[k]),
                )
            )
        return out

    def due(self, window_ends: np.ndarray) -> list[tuple[int, BusStatistics]]:
        """Snapshots at the window ends that fall on whole periods; consumes what they counted.

        Parameters
        ----------
        window_ends : numpy.ndarray
            Ends of the windows just emitted [ns of frame time].

        Returns
        -------
        list of tuple of (int, bridge.frames.BusStatistics)
            (instant [ns], totals of the frames stamped before it) for each end on a whole period.
        """
        ends = [int(e) for e in window_ends if int(e) % SNAPSHOT_PERIOD_NS == 0]
        if not ends:
            return []
        snapshots = self._snapshots(ends)
        last = ends[-1]
        keep = self._t >= last
        self._t, self._status, self._error = self._t[keep], self._status[keep], self._error[keep]
        self._lost = [(t[t >= last], n[t >= last], name) for t, n, name in self._lost if (t >= last).any()]
        self.counted = snapshots[-1]
        return list(zip(ends, snapshots, strict=True))

    def final(self) -> BusStatistics:
        """Totals of everything seen.

        Returns
        -------
        bridge.frames.BusStatistics
            Totals of all the frames queued and counted.
        """
        return self._snapshots([None])[0]
