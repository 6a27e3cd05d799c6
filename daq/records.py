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
#: The code of each verdict name (the inverse of :data:`VERDICTS`).
VERDICT_CODE = {name: code for code, name in enumerate(VERDICTS)}


@dataclass(frozen=True)
class WindowBatch:
    """Derived values, one row per logger window (e.g. 100 ms), in SI units.

    ``*_valid`` flags are False where the value is undefined (speed below threshold, a sensor fault,
    a dropout); the value is then NaN, never a plausible number. ``faults`` is a bit set of
    :data:`FAULT_BITS`. ``verdict`` is the model's mobility verdict, ``measured_verdict`` the one
    from the measurement alone (:mod:`daq.mobility`); both index :data:`VERDICTS`.

    Parameters
    ----------
    t_ns : numpy.ndarray
        End of each window [ns], int64.
    distance_m : numpy.ndarray
        Distance travelled since the first radar reading [m].
    v_true_mps : numpy.ndarray
        True ground speed, from the radar [m/s].
    v_theoretical_mps : numpy.ndarray
        Theoretical speed omega r of the wheel at its rolling radius [m/s].
    wheel_omega_radps : numpy.ndarray
        Wheel angular speed omega, from the pickup [rad/s].
    k3gn_display : numpy.ndarray
        Speed shown on the K3GN panel meter, converted by the calibration [m/s].
    hub_torque_nm : numpy.ndarray
        Mean hub torque over the gate [N m].
    tractive_force_n : numpy.ndarray
        Measured tractive force, from the hub torques of the driven wheels [N].
    force_valid : numpy.ndarray
        Whether ``tractive_force_n`` is defined, bool.
    slip : numpy.ndarray
        Wheel slip 1 - v_true / v_theoretical [-].
    slip_valid : numpy.ndarray
        Whether ``slip`` is defined, bool.
    model_force_n : numpy.ndarray
        The model's tractive force at the measured slip [N].
    residual_n : numpy.ndarray
        Measured minus model tractive force [N].
    variability_pct : numpy.ndarray
        Running variability of the model against the measurement so far [%].
    predicted_sinkage_m : numpy.ndarray
        The model's sinkage z_0 [m].
    contact_pressure_pa : numpy.ndarray
        The model's contact pressure P_vc [Pa].
    terrain_pressure_pa : numpy.ndarray
        Terrain pressure at the critical sinkage, per the model (P2 Eq 1) [Pa].
    sinkage_ok : numpy.ndarray
        Whether the sinkage stays below the critical sinkage, bool.
    clearance_ok : numpy.ndarray
        Whether the sinkage stays below the ground clearance, bool.
    pressure_ok : numpy.ndarray
        Whether the contact pressure stays at or below the critical pressure, bool.
    slip_ok : numpy.ndarray
        Whether the slip stays at or below the critical slip, bool.
    verdict : numpy.ndarray
        The model's verdict, uint8 index into :data:`VERDICTS`.
    measured_verdict : numpy.ndarray
        The measurement's verdict, uint8 index into :data:`VERDICTS`.
    faults : numpy.ndarray
        Fault bit set of :data:`FAULT_BITS`, uint32.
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
        """Rows ``start:stop``.

        Parameters
        ----------
        start : int
            First row.
        stop : int
            Row after the last.

        Returns
        -------
        WindowBatch
            The rows, as views of this batch's columns.
        """
        return WindowBatch(**{k: getattr(self, k)[start:stop] for k in self.column_names()})

    @classmethod
    def concat(cls, batches: Sequence[WindowBatch]) -> WindowBatch:
        """One batch of the rows of ``batches``, in order.

        Parameters
        ----------
        batches : sequence of WindowBatch
            Batches to join.

        Returns
        -------
        WindowBatch
            The joined batch (the batch itself when there is only one).
        """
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
