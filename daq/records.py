"""Columnar batches that flow from the logger to its sinks (MCAP, Rerun, summary).

Everything is a numpy column of equal length; time is integer nanoseconds. The logger produces
these in batches; sinks consume them without knowing how they were computed.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, fields

import numpy as np

from bridge.frames import BusStatistics, FrameBatch

__all__ = ["FAULT_BITS", "K3GN_BLIND", "VERDICTS", "BusStatistics", "FrameBatch", "WindowBatch"]


#: Verdict codes of :attr:`WindowBatch.verdict` and :attr:`WindowBatch.measured_verdict`.
VERDICTS = ("mobile", "at_risk", "immobile", "unknown")


@dataclass(frozen=True)
class WindowBatch:
    """Derived values, one row per logger window (e.g. 100 ms), in SI units.

    ``*_valid`` flags are False where the value is undefined (speed below threshold, a sensor fault,
    a dropout); the value is then NaN, never a plausible number. ``faults`` is a bit set of
    :data:`FAULT_BITS`. ``verdict`` is the model's mobility verdict, ``measured_verdict`` the one
    from the measurement alone (:mod:`daq.mobility`); both index :data:`VERDICTS`.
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
    verdict: np.ndarray  # uint8 index into VERDICTS: the model's
    measured_verdict: np.ndarray  # uint8 index into VERDICTS: the measurement's
    faults: np.ndarray  # uint32 bit set

    def __len__(self) -> int:
        return int(self.t_ns.shape[0])

    @property
    def agree(self) -> np.ndarray:
        """Whether the measured and the model's verdicts are the same known verdict, per window."""
        return (self.verdict == self.measured_verdict) & (self.verdict != VERDICTS.index("unknown"))

    def slice(self, start: int, stop: int) -> WindowBatch:
        """Rows ``start:stop``."""
        return WindowBatch(**{k: getattr(self, k)[start:stop] for k in self.column_names()})

    @classmethod
    def concat(cls, batches: Sequence[WindowBatch]) -> WindowBatch:
        """One batch of the rows of ``batches``, in order."""
        if len(batches) == 1:
            return batches[0]
        return cls(**{k: np.concatenate([getattr(b, k) for b in batches]) for k in cls.column_names()})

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

#: Fault bits during which the K3GN display, fed by the radar, shows nothing meaningful (it reads 0).
K3GN_BLIND = FAULT_BITS["radar_invalid"] | FAULT_BITS["k3gn_comms"]
