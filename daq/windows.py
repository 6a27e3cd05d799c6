"""Streaming windows: decoded signal columns in, one row of engineering values per window out.

Windows are fixed periods of frame time (``t_ns // period_ns``). A window is emitted once a frame at or
after its end has been seen (or at :meth:`WindowAccumulator.finish`), so the result depends only on the
frames, never on how they were split into batches: a live run and an offline analysis of its recording
give identical numbers.

Speeds come from the cumulative pulse counters and the age of their last edge: over a gate of ``G``
windows ending at window ``k``, ``v = ΔC / (ΔE · pulses_per_m)`` with ``E = t_frame − LastEdgeAge`` the
instant of the last counted edge. Lost frames therefore cost no accuracy (the counters are cumulative);
a gate whose end reading is stale (no frame in its last window) is invalid. Slip and force use the same
gate, so they are time-aligned.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from bridge.dbc import signal_modulus
from daq.calibration import Calibration

#: where the radar's and the pickup's cumulative PulseCount wrap (their 16-bit DBC signal)
PULSE_COUNT_MODULUS = signal_modulus("RadarSpeed", "PulseCount")
#: a run of more idle windows than this (no frame near them: every value undefined) is not emitted
MAX_IDLE_WINDOWS = 600
#: the K3GN reading counts as current for this many windows after its frame
_K3GN_FRESH_WINDOWS = 5

#: Fields of a per-window row before the model comparison.
MEASURED_FIELDS = (
    "t_ns",
    "v_true_mps",
    "v_theoretical_mps",
    "wheel_omega_radps",
    "k3gn_display",
    "k3gn_ok",
    "hub_torque_nm",
    "tractive_force_n",
    "force_valid",
    "slip",
    "slip_valid",
    "radar_valid",
    "distance_m",
    "bridge_overrange",
    "bridge_excitation",
    "bridge_shunt_cal",
    "pickup_unarmed",
    "stale_input",
)

Columns = dict[str, np.ndarray]
_MESSAGES = ("TorqueBridge", "TorqueAmpConfig", "RadarSpeed", "WheelPickup", "K3GNDisplay")
_BRIDGE_FLAGS = (
    ("bridge_overrange", "Overrange"),
    ("bridge_excitation", "ExcitationFault"),
    ("bridge_shunt_cal", "ShuntCalActive"),
)


@dataclass
class _Unwrapper:
    """Unwraps a 16-bit cumulative counter across batches."""

    last_raw: int | None = None
    offset: int = 0

    def __call__(self, raw: np.ndarray) -> np.ndarray:
        raw = raw.astype(np.int64)
        if raw.size == 0:
            return raw
        previous = np.concatenate(([raw[0] if self.last_raw is None else self.last_raw], raw[:-1]))
        wraps = np.cumsum(raw < previous) * PULSE_COUNT_MODULUS
        out = raw + self.offset + wraps
        self.offset += int(wraps[-1])
        self.last_raw = int(raw[-1])
        return out


@dataclass
class _Pending:
    """Columns of one message not yet consumed by a closed window (sorted by time)."""

    columns: Columns = field(default_factory=dict)

    def extend(self, new: Columns) -> None:
        if not self.columns:
            self.columns = {k: np.asarray(v) for k, v in new.items()}
        else:
            self.columns = {k: np.concatenate((self.columns[k], new[k])) for k in self.columns}
        order = np.argsort(self.columns["t_ns"], kind="stable")
        if np.any(order != np.arange(order.size)):
            self.columns = {k: v[order] for k, v in self.columns.items()}

    def t(self) -> np.ndarray:
        return self.columns.get("t_ns", np.zeros(0, np.int64))

    def keep_from(self, t_ns: int) -> None:
        """Drop rows before ``t_ns`` but keep the last one before it (the carried reading)."""
        t = self.t()
        if t.size == 0:
            return
        cut = max(int(np.searchsorted(t, t_ns, side="left")) - 1, 0)
        self.columns = {k: v[cut:] for k, v in self.columns.items()}


def _last_before(t: np.ndarray, ends: np.ndarray) -> np.ndarray:
    """Index of the last row with t < end for each end (-1 where there is none)."""
    return np.searchsorted(t, ends, side="left") - 1


def _window_any(t: np.ndarray, flag: np.ndarray, starts: np.ndarray, ends: np.ndarray) -> np.ndarray:
    """Whether ``flag`` is set in any row within each window [start, end)."""
    lo = np.searchsorted(t, starts, side="left")
    hi = np.searchsorted(t, ends, side="left")
    csum = np.concatenate(([0], np.cumsum(flag.astype(np.int64))))
    return (csum[hi] - csum[lo]) > 0


def _window_sum(
    t: np.ndarray, x: np.ndarray, starts: np.ndarray, ends: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Sum and count of ``x`` within each window [start, end)."""
    lo = np.searchsorted(t, starts, side="left")
    hi = np.searchsorted(t, ends, side="left")
    sums = np.array([x[a:b].sum() for a, b in zip(lo, hi, strict=True)], dtype=float)
    return sums, (hi - lo).astype(np.int64)


class WindowAccumulator:
    """Turns decoded message columns into per-window engineering values.

    ``add(message_name, columns)`` takes the decoded columns of one message (``t_ns`` plus the DBC
    signals in physical units, sorted by time); ``emit()`` returns the windows closed so far and
    ``finish()`` all the rest, each as a dict of equal-length arrays named :data:`MEASURED_FIELDS`.

    Parameters
    ----------
    calibration : daq.calibration.Calibration
        The logger's calibration (window period, gate, conversion constants).
    """

    def __init__(self, calibration: Calibration) -> None:
        self.cal = calibration
        self._pending = {name: _Pending() for name in _MESSAGES}
        self._radar_unwrap = _Unwrapper()
        self._pickup_unwrap = _Unwrapper()
        self._next_window: int | None = None
        self._latest_t: int | None = None
        self._history: Columns | None = None  # per-window end readings of the last G windows
        self._first_radar_count: float | None = None
        #: frames stamped inside windows already emitted (out of order by more than the window):
        #: recorded and counted as decoded, but those windows are not reopened for them
        self.late = 0

    def add(self, message: str, columns: Columns) -> None:
        """Queue decoded columns of ``message``; other messages are ignored.

        Parameters
        ----------
        message : str
            The DBC message's name.
        columns : dict of str to numpy.ndarray
            ``t_ns`` [ns] plus the message's signals in physical units, sorted by time.
        """
        pending = self._pending.get(message)
        t = np.asarray(columns["t_ns"], dtype=np.int64)
        if pending is None or t.size == 0:
            return
        columns = dict(columns, t_ns=t)
        if message == "RadarSpeed":
            columns["count"] = self._radar_unwrap(np.asarray(columns["PulseCount"]))
            if self._first_radar_count is None:
                self._first_radar_count = float(columns["count"][np.argmin(t)])
        elif message == "WheelPickup":
            columns["count"] = self._pickup_unwrap(np.asarray(columns["PulseCount"]))
        pending.extend(columns)
        first = int(t.min()) // self.cal.period_ns
        if self._history is None:  # frames late for a window already emitted do not reopen it
            self._next_window = first if self._next_window is None else min(self._next_window, first)
        elif self._next_window is not None and first < self._next_window:
            self.late += int(np.count_nonzero(t < self._next_window * self.cal.period_ns))
        self._latest_t = int(t.max()) if self._latest_t is None else max(self._latest_t, int(t.max()))

    def _hub_torque(self, c: Columns) -> np.ndarray:
        """Counts -> volts -> mV/V -> N·m, with the amplifier settings last reported before each frame."""
        cal = self.cal
        t = c["t_ns"]
        config = self._pending["TorqueAmpConfig"].columns
        gain = np.full(t.size, cal.default_amplifier_gain)
        full_scale = np.full(t.size, cal.default_adc_full_scale_v)
        if config:
            idx = _last_before(config["t_ns"], t + 1)
            seen = idx >= 0
            gain[seen] = np.asarray(config["AmplifierGain"], float)[idx[seen]]
            full_scale[seen] = np.asarray(config["AdcFullScale"], float)[idx[seen]]
        volts = np.asarray(c["BridgeCounts"], float) / 2 ** (cal.adc_bits - 1) * full_scale
        with np.errstate(divide="ignore", invalid="ignore"):
            mv_per_v = 1000.0 * volts / gain / np.asarray(c["ExcitationSense"], float)
        return (mv_per_v - cal.zero_offset_mv_v) / cal.bridge_sensitivity_mv_v_per_nm

    def emit(self) -> Columns | None:
        """Windows closed by the frames seen so far.

        Returns
        -------
        dict of str to numpy.ndarray or None
            Equal-length columns named :data:`MEASURED_FIELDS`, one row per window (``None`` if none).
        """
        return self._close(last=False)

    def finish(self) -> Columns | None:
        """Every remaining window, the last one included.

        Returns
        -------
        dict of str to numpy.ndarray or None
            Equal-length columns named :data:`MEASURED_FIELDS`, one row per window (``None`` if none).
        """
        return self._close(last=True)

    def _close(self, last: bool) -> Columns | None:
        """The windows before the latest frame's, and with ``last`` that one too."""
        start_window = self._next_window
        if self._latest_t is None or start_window is None:
            return None
        stop_window = self._latest_t // self.cal.period_ns + int(last)
        if stop_window <= start_window:
            return None
        period = self.cal.period_ns
        windows = self._windows_between(start_window, stop_window)
        starts, ends = windows * period, (windows + 1) * period
        current = self._readings(starts, ends)
        rows = self._gate(current)
        self._next_window = stop_window
        for pending in self._pending.values():
            pending.keep_from(int(stop_window * period))
        return rows

    def _windows_between(self, start: int, stop: int) -> np.ndarray:
        """Windows ``start..stop-1`` less runs of over :data:`MAX_IDLE_WINDOWS` idle ones.

        A window is idle when no frame lies within the windows its values or its gate's successors
        depend on (``gate_windows`` after it, ``max(gate_windows, K3GN freshness)`` before it); so a
        clock jump in the frames' times costs a bounded number of windows, not memory without bound.
        """
        if stop - start <= MAX_IDLE_WINDOWS:
            return np.arange(start, stop, dtype=np.int64)
        g = self.cal.gate_windows
        reach = max(g, _K3GN_FRESH_WINDOWS + 1)
        times = np.concatenate([p.t() for p in self._pending.values()])
        busy = np.unique(times // self.cal.period_ns)
        lo = np.clip(busy - g, start, stop)
        hi = np.maximum.accumulate(np.clip(busy + reach + 1, start, stop))
        lo, hi = np.concatenate(([start], lo, [stop])), np.concatenate(([start], hi, [stop]))
        new_run = np.concatenate(([True], lo[1:] - hi[:-1] > MAX_IDLE_WINDOWS))
        firsts = lo[new_run]
        lasts = np.maximum.reduceat(hi, np.flatnonzero(new_run))
        return np.concatenate([np.arange(a, b, dtype=np.int64) for a, b in zip(firsts, lasts, strict=True)])

    def _readings(self, starts: np.ndarray, ends: np.ndarray) -> Columns:
        """Per-window end readings (cumulative counters, edge instants) and in-window sums/flags."""
        out: Columns = {"t_ns": ends}
        for name, key in (("RadarSpeed", "radar"), ("WheelPickup", "pickup")):
            c, t = self._pending[name].columns, self._pending[name].t()
            idx = _last_before(t, ends)
            has = (idx >= 0) & (idx < t.size)
            fresh = has & (t[np.clip(idx, 0, None)] >= starts) if t.size else has
            safe = np.clip(idx, 0, max(t.size - 1, 0))
            if t.size:
                count = np.where(has, c["count"][safe], np.nan)
                edge = np.where(has, t[safe] * 1e-9 - np.asarray(c["LastEdgeAge"], float)[safe], np.nan)
            else:
                count = edge = np.full(ends.size, np.nan)
            out[f"{key}_count"], out[f"{key}_edge_s"], out[f"{key}_fresh"] = count, edge, fresh
            flag_name = "SignalValid" if name == "RadarSpeed" else "Armed"
            out[f"{key}_bad"] = (
                _window_any(t, np.asarray(c[flag_name]) < 0.5, starts, ends) if t.size else ~fresh
            )
        c, t = self._pending["TorqueBridge"].columns, self._pending["TorqueBridge"].t()
        if t.size:
            out["torque_sum"], out["torque_n"] = _window_sum(t, self._hub_torque(c), starts, ends)
            for flag, sig in _BRIDGE_FLAGS:
                out[flag] = _window_any(t, np.asarray(c[sig]) > 0.5, starts, ends)
        else:
            out["torque_sum"], out["torque_n"] = np.zeros(ends.size), np.zeros(ends.size, np.int64)
            for flag, _ in _BRIDGE_FLAGS:
                out[flag] = np.zeros(ends.size, bool)
        c, t = self._pending["K3GNDisplay"].columns, self._pending["K3GNDisplay"].t()
        idx = _last_before(t, ends)
        has = idx >= 0
        safe = np.clip(idx, 0, max(t.size - 1, 0))
        if t.size:
            scale = self.cal.k3gn_display_to_mps
            display = (
                scale * np.asarray(c["PresentValue"], float) / 10.0 ** np.asarray(c["DecimalPoint"], float)
            )
            ok = np.asarray(c["CommsStatus"]) == 0
            out["k3gn_display"] = np.where(has, display[safe], np.nan)
            out["k3gn_ok"] = has & ok[safe] & (t[safe] >= starts - _K3GN_FRESH_WINDOWS * self.cal.period_ns)
        else:
            out["k3gn_display"], out["k3gn_ok"] = np.full(ends.size, np.nan), np.zeros(ends.size, bool)
        return out

    def _gate(self, current: Columns) -> Columns:
        """Differences over the gate of G windows, using the carried history of earlier windows."""
        cal, g = self.cal, self.cal.gate_windows
        n_new = current["t_ns"].size
        hist = self._history
        full = current if hist is None else {k: np.concatenate((hist[k], current[k])) for k in current}
        n_hist = 0 if hist is None else hist["t_ns"].size
        sel = np.arange(n_hist, n_hist + n_new)
        back = sel - g
        has_back = back >= 0
        b = np.clip(back, 0, None)

        def gated_rate(key: str) -> tuple[np.ndarray, np.ndarray]:
            d_count = full[f"{key}_count"][sel] - full[f"{key}_count"][b]
            d_edge = full[f"{key}_edge_s"][sel] - full[f"{key}_edge_s"][b]
            with np.errstate(divide="ignore", invalid="ignore"):
                rate = np.where(d_count > 0, d_count / d_edge, 0.0)
            bad = np.zeros(n_new, bool)
            for j in range(g):
                bad |= full[f"{key}_bad"][np.clip(sel - j, 0, None)]
            valid = has_back & full[f"{key}_fresh"][sel] & np.isfinite(rate) & ~bad
            return np.where(valid, rate, np.nan), valid

        radar_hz, radar_valid = gated_rate("radar")
        pickup_hz, pickup_valid = gated_rate("pickup")
        v_true = radar_hz / cal.radar_pulses_per_m
        omega = 2 * np.pi * pickup_hz / (cal.pickup_teeth * cal.pickup_gear_ratio)
        v_theo = omega * cal.rolling_radius_m

        t_sum = np.zeros(n_new)
        t_n = np.zeros(n_new, np.int64)
        flags = {k: np.zeros(n_new, bool) for k, _ in _BRIDGE_FLAGS}
        for j in range(g):
            idx = sel - j
            ok = idx >= 0
            ii = np.clip(idx, 0, None)
            t_sum += np.where(ok, full["torque_sum"][ii], 0.0)
            t_n += np.where(ok, full["torque_n"][ii], 0)
            for k in flags:
                flags[k] |= ok & full[k][ii]
        force_valid = (t_n > 0) & has_back & ~np.logical_or.reduce(list(flags.values()))
        with np.errstate(invalid="ignore", divide="ignore"):
            torque = np.where(force_valid, t_sum / np.maximum(t_n, 1), np.nan)
        force = torque * cal.driven_wheels / cal.rolling_radius_m

        slip_valid = radar_valid & pickup_valid & (v_theo >= cal.min_speed_mps)
        with np.errstate(invalid="ignore", divide="ignore"):
            slip = np.where(slip_valid, 1.0 - v_true / v_theo, np.nan)

        base = np.nan if self._first_radar_count is None else self._first_radar_count
        distance = (full["radar_count"][sel] - base) / cal.radar_pulses_per_m

        keep = max(n_hist + n_new - g, 0)
        self._history = {k: v[keep:] for k, v in full.items()}
        return {
            "t_ns": current["t_ns"],
            "v_true_mps": v_true,
            "v_theoretical_mps": v_theo,
            "wheel_omega_radps": omega,
            "k3gn_display": current["k3gn_display"],
            "k3gn_ok": current["k3gn_ok"],
            "hub_torque_nm": torque,
            "tractive_force_n": force,
            "force_valid": force_valid,
            "slip": slip,
            "slip_valid": slip_valid,
            "radar_valid": radar_valid,
            "distance_m": distance,
            "bridge_overrange": flags["bridge_overrange"],
            "bridge_excitation": flags["bridge_excitation"],
            "bridge_shunt_cal": flags["bridge_shunt_cal"],
            "pickup_unarmed": current["pickup_bad"],
            "stale_input": ~(current["radar_fresh"] & current["pickup_fresh"]) | (current["torque_n"] == 0),
        }
