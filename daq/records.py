"""Columnar batches that flow from the logger to its sinks (MCAP, Rerun, summary).

Everything is a numpy column of equal length; time is integer nanoseconds. The logger produces
these in batches; sinks consume them without knowing how they were computed.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields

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


#: Verdict codes of :attr:`WindowBatch.verdict`.
VERDICTS = ("mobile", "at_risk", "immobile", "unknown")


@dataclass(frozen=True)
class WindowBatch:
    """Derived values, one row per logger window (e.g. 100 ms), in SI units.

    ``*_valid`` flags are False where the value is undefined (speed below threshold, a sensor fault,
    a dropout); the value is then NaN, never a plausible number. ``faults`` is a bit set of
    :data:`FAULT_BITS`.
    """

    t_ns: np.ndarray
    distance_m: np.ndarray
    v_true_mps: np.ndarray
    v_theoretical_mps: np.ndarray
    wheel_omega_radps: np.ndarray
    k3gn_display: np.ndarray
    hub_torque_nm: np.ndarray
    tractive_force_n: np.ndarray
    force_valid: np.ndarray
    slip: np.ndarray
    slip_valid: np.ndarray
    model_force_n: np.ndarray
    residual_n: np.ndarray
    variability_pct: np.ndarray
    predicted_sinkage_m: np.ndarray
    contact_pressure_pa: np.ndarray
    terrain_pressure_pa: np.ndarray
    sinkage_ok: np.ndarray
    clearance_ok: np.ndarray
    pressure_ok: np.ndarray
    slip_ok: np.ndarray
    verdict: np.ndarray  # uint8 index into VERDICTS
    faults: np.ndarray  # uint32 bit set

    def __len__(self) -> int:
        return int(self.t_ns.shape[0])

    @classmethod
    def column_names(cls) -> tuple[str, ...]:
        """Names of the columns, in order."""
        return tuple(f.name for f in fields(cls))


#: Fault bits of :attr:`WindowBatch.faults`.
FAULT_BITS = {
    "bridge_overrange": 1 << 0,
    "bridge_excitation": 1 << 1,
    "bridge_shunt_cal": 1 << 2,
    "radar_invalid": 1 << 3,
    "pickup_unarmed": 1 << 4,
    "k3gn_comms": 1 << 5,
    "frames_lost": 1 << 6,
    "error_frames": 1 << 7,
    "stale_input": 1 << 8,
}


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
