"""What a replay did: frames sent and refused, and how late each frame left after its deadline."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

#: lateness bins [ns]: bin 0 is [0, FIRST_EDGE_NS), bin k >= 1 [FIRST_EDGE_NS * RATIO**(k-1), ... * RATIO**k)
FIRST_EDGE_NS = 100
RATIO = 1.02
#: the last bin ends at 100 s; later sends count there
N_BINS = 1 + math.ceil(math.log(100e9 / FIRST_EDGE_NS) / math.log(RATIO))


class LatenessHistogram:
    """Lateness [ns] of sends, in log-spaced bins (2 % wide) so that memory stays flat however long."""

    def __init__(self) -> None:
        self.counts = np.zeros(N_BINS, np.int64)
        self.count = 0
        self.max_ns = 0
        self.total_ns = 0

    def add(self, late_ns: int) -> None:
        """Count one send.

        Parameters
        ----------
        late_ns : int
            How late it left after its deadline [ns] (negative: early, counted as 0).
        """
        late_ns = max(late_ns, 0)
        index = 0 if late_ns < FIRST_EDGE_NS else 1 + int(math.log(late_ns / FIRST_EDGE_NS) / math.log(RATIO))
        self.counts[min(index, N_BINS - 1)] += 1
        self.count += 1
        self.total_ns += late_ns
        self.max_ns = max(self.max_ns, late_ns)

    def quantile_ns(self, q: float) -> int | None:
        """Upper edge of the bin holding a quantile.

        Parameters
        ----------
        q : float
            The quantile, 0..1.

        Returns
        -------
        int or None
            The bin's upper edge [ns], at most the maximum; None if nothing was counted.
        """
        if self.count == 0:
            return None
        index = int(np.searchsorted(np.cumsum(self.counts), math.ceil(q * self.count)))
        upper = FIRST_EDGE_NS * RATIO**index
        return min(round(upper), self.max_ns)


@dataclass
class ReplayStats:
    """Counts and timing of a replay; lateness = send instant minus deadline [ns] (paced replays only).

    Parameters
    ----------
    sent : int
        Frames the bus accepted.
    refused : int
        Frames the bus refused (full queue, transmit buffer busy).
    skipped : int
        Frames read but not sent: outside --start/--end, not matching --filter, error frames.
    passes : int
        Passes over the file that played a frame (``--loop``).
    wall_ns : int
        Wall time from the first deadline to the last send [ns].
    recorded_ns : int
        Span of recorded time that was played, summed over passes [ns].
    interrupted : bool
        Stopped by the caller (SIGINT, SIGTERM) before the end.
    lateness : LatenessHistogram
        Lateness of the sends.
    """

    #: frames the bus accepted
    sent: int = 0
    #: frames the bus refused (full queue, transmit buffer busy)
    refused: int = 0
    #: frames read but not sent: outside --start/--end, not matching --filter, error frames
    skipped: int = 0
    #: passes over the file that played a frame (``--loop``)
    passes: int = 0
    #: wall time from the first deadline to the last send [ns]
    wall_ns: int = 0
    #: span of recorded time that was played, summed over passes [ns]
    recorded_ns: int = 0
    #: stopped by the caller (SIGINT, SIGTERM) before the end
    interrupted: bool = False
    lateness: LatenessHistogram = field(default_factory=LatenessHistogram)

    def as_dict(self) -> dict[str, object]:
        """Plain numbers for JSON: counts, seconds and lateness percentiles [µs].

        Returns
        -------
        dict of str to object
            The counts, ``wall_s`` and ``recorded_s`` [s], ``interrupted``, and ``late_p50_us``,
            ``late_p99_us``, ``late_max_us`` [µs] (None when no send was timed).
        """

        def us(value: int | None) -> float | None:
            return None if value is None else round(value / 1e3, 3)

        return {
            "sent": self.sent,
            "refused": self.refused,
            "skipped": self.skipped,
            "passes": self.passes,
            "wall_s": round(self.wall_ns / 1e9, 6),
            "recorded_s": round(self.recorded_ns / 1e9, 6),
            "interrupted": self.interrupted,
            "late_p50_us": us(self.lateness.quantile_ns(0.5)),
            "late_p99_us": us(self.lateness.quantile_ns(0.99)),
            "late_max_us": us(self.lateness.max_ns if self.lateness.count else None),
        }
