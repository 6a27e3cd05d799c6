"""Frames and bus counters as the bus side hands them on: columnar batches of raw CAN frames.

Shared by the bridge (decoding, counters, the rig) and the logger; time is integer nanoseconds.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class FrameBatch:
    """Raw CAN frames as columns: ``data`` is (n, 8) uint8, zero-padded past ``dlc``."""

    t_ns: np.ndarray  # int64
    arbitration_id: np.ndarray  # uint32
    is_extended: np.ndarray  # bool
    is_remote: np.ndarray  # bool
    is_error: np.ndarray  # bool
    dlc: np.ndarray  # uint8
    data: np.ndarray  # uint8, shape (n, 8)

    def __len__(self) -> int:
        return int(self.t_ns.shape[0])

    @classmethod
    def empty(cls) -> FrameBatch:
        """A batch of no frames."""
        return cls(
            t_ns=np.zeros(0, np.int64),
            arbitration_id=np.zeros(0, np.uint32),
            is_extended=np.zeros(0, bool),
            is_remote=np.zeros(0, bool),
            is_error=np.zeros(0, bool),
            dlc=np.zeros(0, np.uint8),
            data=np.zeros((0, 8), np.uint8),
        )


@dataclass
class BusStatistics:
    """Counters of the receive and decode path; ``received == decoded + sum(rejected)``."""

    received: int = 0
    decoded: int = 0
    rejected: dict[str, int] = field(
        default_factory=lambda: {"unknown_id": 0, "wrong_dlc": 0, "out_of_range": 0, "malformed": 0}
    )
    lost: dict[str, int] = field(default_factory=dict)  # per message, from rolling-counter gaps
    error_frames: int = 0
    queue_overflow: int = 0

    @property
    def rejected_total(self) -> int:
        return sum(self.rejected.values())

    @property
    def lost_total(self) -> int:
        return sum(self.lost.values())
