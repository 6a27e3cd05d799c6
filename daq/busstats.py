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
        """Queue a batch's outcomes; ``lost`` maps a message to (times of its lossy gaps, frames lost)."""
        self._t = np.concatenate((self._t, frames.t_ns))
        self._status = np.concatenate((self._status, decoded.status))
        self._error = np.concatenate((self._error, frames.is_error))
        self._lost.extend((t, n, name) for name, (t, n) in lost.items() if t.size)

    def _upto(self, end_ns: int | None) -> BusStatistics:
        """Totals of the frames stamped before ``end_ns`` (all if None), without consuming them."""
        take = np.ones(self._t.size, bool) if end_ns is None else self._t < end_ns
        status = self._status[take]
        codes = np.bincount(status, minlength=len(REJECT_REASONS) + 1)
        base = self.counted
        lost = dict(base.lost)
        for t, n, name in self._lost:
            got = int(n[t < end_ns].sum()) if end_ns is not None else int(n.sum())
            if got:
                lost[name] = lost.get(name, 0) + got
        return BusStatistics(
            received=base.received + int(take.sum()),
            decoded=base.decoded + int(codes[0]),
            rejected={r: base.rejected.get(r, 0) + int(codes[i + 1]) for i, r in enumerate(REJECT_REASONS)},
            lost=lost,
            error_frames=base.error_frames + int(self._error[take].sum()),
        )

    def due(self, window_ends: np.ndarray) -> list[tuple[int, BusStatistics]]:
        """Snapshots at the window ends that fall on whole periods; consumes what they counted."""
        out = []
        for end in (int(e) for e in window_ends if int(e) % SNAPSHOT_PERIOD_NS == 0):
            snapshot = self._upto(end)
            out.append((end, snapshot))
            keep = self._t >= end
            self._t, self._status, self._error = self._t[keep], self._status[keep], self._error[keep]
            self._lost = [(t[t >= end], n[t >= end], name) for t, n, name in self._lost if (t >= end).any()]
            self.counted = snapshot
        return out

    def final(self) -> BusStatistics:
        """Totals of everything seen."""
        return self._upto(None)
