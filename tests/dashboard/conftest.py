"""Hand-built window batches for the dashboard and plot tests."""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import pytest

from daq.records import FAULT_BITS, VERDICTS, WindowBatch

WINDOW_NS = 100_000_000  # 100 ms logger windows


def build_windows(
    n: int,
    *,
    t0_ns: int = 0,
    invalid: Sequence[int] = (),
    verdicts: Sequence[str] | None = None,
    faults: dict[int, str] | None = None,
) -> WindowBatch:
    """``n`` windows of a run at 12 km/h theoretical and 20 % slip, 1 kN steps of force.

    ``invalid`` rows have force and slip flagged invalid (NaN); ``verdicts`` gives a verdict per row
    (default all 'mobile'); ``faults`` maps a row to a fault name active in that row only.
    """
    rows = np.arange(n)
    v_theoretical = np.full(n, 12.0 / 3.6)
    slip = np.full(n, 0.20)
    v_true = v_theoretical * (1.0 - slip)
    force = 5000.0 + 1000.0 * rows
    valid = np.ones(n, dtype=bool)
    valid[list(invalid)] = False
    force[~valid] = np.nan
    slip[~valid] = np.nan
    codes = [VERDICTS.index(v) for v in verdicts] if verdicts is not None else [0] * n
    bits = np.zeros(n, dtype=np.uint32)
    for row, name in (faults or {}).items():
        bits[row] |= FAULT_BITS[name]
    sinkage = np.full(n, 0.25)
    t_ns = t0_ns + rows.astype(np.int64) * WINDOW_NS
    return WindowBatch(
        t_ns=t_ns,
        distance_m=t_ns * 1e-9 * v_true,
        v_true_mps=v_true,
        v_theoretical_mps=v_theoretical,
        wheel_omega_radps=v_theoretical / 0.58,
        k3gn_display=v_true.copy(),
        hub_torque_nm=force * 0.58,
        tractive_force_n=force,
        force_valid=valid,
        slip=slip,
        slip_valid=valid.copy(),
        model_force_n=np.full(n, 7000.0),
        residual_n=force - 7000.0,
        variability_pct=np.full(n, 19.2),
        predicted_sinkage_m=sinkage,
        contact_pressure_pa=np.full(n, 30e3),
        terrain_pressure_pa=np.full(n, 17e3),
        sinkage_ok=sinkage < 0.10,
        clearance_ok=sinkage < 0.48,
        pressure_ok=np.zeros(n, dtype=bool),
        slip_ok=np.ones(n, dtype=bool),
        verdict=np.asarray(codes, dtype=np.uint8),
        measured_verdict=np.asarray(codes, dtype=np.uint8),
        faults=bits,
    )


@pytest.fixture
def make_windows() -> Callable[..., WindowBatch]:
    """The factory :func:`build_windows`."""
    return build_windows
