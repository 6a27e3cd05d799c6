"""The dashboard's read-out of the current values: one markdown document per batch of windows.

Each value is the batch's latest valid one, in the summary's units; a value with no valid window in
the batch reads "—" (never a stale or made-up number).
"""

from __future__ import annotations

import numpy as np

from daq.records import VERDICTS, WindowBatch

NO_VALUE = "—"


def latest(values: np.ndarray, valid: np.ndarray | None = None) -> float | None:
    """The last finite (and valid) value of ``values``, None if there is none.

    Parameters
    ----------
    values : numpy.ndarray
        The values.
    valid : numpy.ndarray, optional
        Validity flags, one per value.

    Returns
    -------
    float or None
        The value.
    """
    v = np.asarray(values, dtype=float)
    keep = np.isfinite(v)
    if valid is not None:
        keep &= np.asarray(valid, dtype=bool)
    rows = np.flatnonzero(keep)
    return None if rows.size == 0 else float(v[rows[-1]])


def _fmt(value: float | None, scale: float, spec: str, unit: str) -> str:
    return NO_VALUE if value is None else f"{value * scale:{spec}} {unit}"


def verdict_name(codes: np.ndarray) -> str:
    """Name of the last verdict code of ``codes`` (``unknown`` for an out-of-range code).

    Parameters
    ----------
    codes : numpy.ndarray
        Verdict codes (into VERDICTS).

    Returns
    -------
    str
        The verdict's name.
    """
    code = int(np.asarray(codes)[-1])
    return VERDICTS[code] if 0 <= code < len(VERDICTS) else "unknown"


def readout_markdown(batch: WindowBatch, path_length_m: float | None) -> str:
    """Distance and path progress, speed, slip, measured and model force, measured and model mobility.

    Parameters
    ----------
    batch : daq.records.WindowBatch
        The batch of windows.
    path_length_m : float or None
        Length of the path [m]; None (or 0) shows no progress.

    Returns
    -------
    str
        The markdown document.
    """
    distance = latest(batch.distance_m)
    progress = ""
    if distance is not None and path_length_m:
        progress = f" of {path_length_m:.0f} m ({100.0 * distance / path_length_m:.0f} %)"
    speed = latest(batch.v_true_mps)
    slip = latest(batch.slip, batch.slip_valid)
    force = latest(batch.tractive_force_n, batch.force_valid)
    model = latest(batch.model_force_n)
    lines = [
        f"## {_fmt(distance, 1.0, '.1f', 'm')}{progress}",
        f"## {_fmt(speed, 3.6, '.1f', 'km/h')}",
        f"## slip {_fmt(slip, 100.0, '.1f', '%')}",
        "",
        "| tractive force | |",
        "|---|---|",
        f"| measured | **{_fmt(force, 1e-3, '.2f', 'kN')}** |",
        f"| model at measured slip | **{_fmt(model, 1e-3, '.2f', 'kN')}** |",
        "",
        "| mobility | |",
        "|---|---|",
        f"| measured | **{verdict_name(batch.measured_verdict)}** |",
        f"| model | **{verdict_name(batch.verdict)}** |",
    ]
    return "\n".join(lines) + "\n"
