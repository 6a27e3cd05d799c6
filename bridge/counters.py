"""Lost-frame counting from each message's 4-bit rolling counter, vectorised and streaming.

For consecutive frames of one message with counters ``c0, c1`` and times ``t0, t1`` [ns]:

    r      = (c1 - c0 - 1) mod 16                 frames lost, as far as the counter can tell
    n_t    = round((t1 - t0) / cycle) - 1         frames lost, as far as the time gap can tell
    lost   = r + 16 k,  k = max(0, floor((n_t - r + 2) / 16))

i.e. the loss consistent with the counter residue, plus whole counter wraps only where the time gap
shows at least 14 further cycles. Bursts longer than 16 frames are counted exactly while the arrival
jitter stays within 2 cycles; a sender that stalls for fewer than 14 cycles (frames stamped on arrival,
as SocketCAN does) is not mistaken for loss. Between the two the counter alone cannot tell.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from cantools.database.can import Database

from bridge.batch_decode import DecodedBatch
from bridge.dbc import cycle_time_ns, load_database, signal_modulus
from model.errors import ParameterError

#: name of the rolling-counter signal in every message
COUNTER_SIGNAL = "Counter"
#: modulus of the DBC's rolling ``Counter`` signals (their width: 4 bits, 16)
COUNTER_MODULUS = signal_modulus("TorqueBridge", COUNTER_SIGNAL)
#: a time gap counts as a further counter wrap only from ``modulus - WRAP_SLACK`` cycles beyond the
#: residue on, so a sender stall of up to 13 cycles (frames stamped on arrival) is not taken for loss
WRAP_SLACK = 2


def lost_per_gap(
    t_ns: np.ndarray, counter: np.ndarray, cycle_ns: int, modulus: int = COUNTER_MODULUS
) -> np.ndarray:
    """Frames lost in each gap between consecutive frames (length ``len(t_ns) - 1``), int64.

    Parameters
    ----------
    t_ns : arrival times [ns], in arrival order
    counter : rolling counter values, same length
    cycle_ns : the message's cycle time [ns]
    modulus : counter modulus (16 for a 4-bit counter)
    """
    if cycle_ns <= 0:
        raise ParameterError(f"cycle_ns={cycle_ns} must be > 0")
    t = np.asarray(t_ns, dtype=np.int64)
    c = np.asarray(counter, dtype=np.int64)
    if t.shape != c.shape:
        raise ParameterError(f"t_ns and counter differ in shape: {t.shape} != {c.shape}")
    residue = np.mod(np.diff(c) - 1, modulus)
    from_time = (np.diff(t) + cycle_ns // 2) // cycle_ns - 1
    wraps = np.maximum(0, np.floor_divide(from_time - residue + WRAP_SLACK, modulus))
    return residue + modulus * wraps


class CounterTracker:
    """Running lost-frame totals per message, carrying the last (t_ns, counter) across batches."""

    def __init__(self, cycle_ns: Mapping[str, int], modulus: int = COUNTER_MODULUS) -> None:
        self.cycle_ns = dict(cycle_ns)
        self.modulus = modulus
        #: frames lost so far, per message
        self.lost: dict[str, int] = dict.fromkeys(self.cycle_ns, 0)
        self._last: dict[str, tuple[int, int]] = {}

    @classmethod
    def from_database(cls, db: Database | None = None) -> CounterTracker:
        """A tracker for every message of ``db`` (the package DBC by default) with its cycle time."""
        db = load_database() if db is None else db
        return cls({m.name: cycle_time_ns(m) for m in db.messages})

    def update(self, message: str, t_ns: np.ndarray, counter: np.ndarray) -> int:
        """Count the frames lost in this batch of ``message`` (including the gap to the last batch)."""
        return int(self.gaps(message, t_ns, counter)[1].sum())

    def gaps(self, message: str, t_ns: np.ndarray, counter: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Like :meth:`update`, but per gap: (time of the frame after each lossy gap [ns], frames lost)."""
        if message not in self.cycle_ns:
            raise ParameterError(f"message={message!r} has no cycle time (known: {', '.join(self.cycle_ns)})")
        t = np.asarray(t_ns, dtype=np.int64)
        c = np.asarray(counter, dtype=np.int64)
        if t.shape[0] == 0:
            return np.zeros(0, np.int64), np.zeros(0, np.int64)
        if message in self._last:
            t0, c0 = self._last[message]
            t, c = np.concatenate(([t0], t)), np.concatenate(([c0], c))
        lost = lost_per_gap(t, c, self.cycle_ns[message], self.modulus)
        self._last[message] = (int(t[-1]), int(c[-1]))
        self.lost[message] += int(lost.sum())
        lossy = lost > 0
        return t[1:][lossy], lost[lossy]

    def update_decoded(self, batch: DecodedBatch) -> int:
        """Update from every message of a decoded batch that carries a ``Counter``; total lost."""
        return sum(
            self.update(name, decoded.t_ns, decoded.signals[COUNTER_SIGNAL])
            for name, decoded in batch.messages.items()
            if COUNTER_SIGNAL in decoded.signals and name in self.cycle_ns
        )
