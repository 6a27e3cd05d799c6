"""The run summary: running totals over the logger's windows, as a table or one JSON object."""

from __future__ import annotations

import math
from array import array
from dataclasses import dataclass, field

import numpy as np

from daq.records import VERDICTS, BusStatistics, WindowBatch

#: Below this true speed, with the wheel turning, a window counts as spinning in place [m/s].
STUCK_SPEED_MPS = 0.1
#: Spinning in place for at least this long, after the vehicle has moved, is a stuck event [s].
STUCK_MIN_S = 1.0
#: Without radar lock, a window counts as standing only if the last ground speed was below this [m/s].
STUCK_APPROACH_MPS = 1.0
#: Windows are "mobile" (counted in the means) from this true speed on [m/s].
MOBILE_SPEED_MPS = 0.3


@dataclass
class SummaryAccumulator:
    """Running totals of the windows; identical for a live run and its offline analysis.

    Means of tractive force and slip are over *mobile* windows (true speed >= 0.3 m/s, not stuck,
    value valid), as the papers exclude starting, stopping and stuck time. A stuck event is at least
    1 s, after the vehicle first moved, of the wheel turning (theoretical speed >= 0.3 m/s) while the
    ground speed is below 0.1 m/s, or the radar has no lock after the vehicle had slowed below 1 m/s;
    its windows from the first second on are stuck time.
    The verdict is the most frequent model verdict over the windows that have one.
    """

    period_s: float
    first_t_ns: int | None = None
    last_t_ns: int | None = None
    distance_m: float = 0.0
    force_sum_n: float = 0.0
    slip_sum: float = 0.0
    #: end times [ns] of the windows counted in the means (compact: 8 bytes a window)
    force_windows: array = field(default_factory=lambda: array("q"))
    slip_windows: array = field(default_factory=lambda: array("q"))
    stuck_events: int = 0
    stuck_windows: int = 0
    _moved: bool = False
    _spin_windows: int = 0
    _last_speed: float = 0.0
    verdicts: dict[str, int] = field(default_factory=lambda: dict.fromkeys(VERDICTS, 0))

    def add(self, w: WindowBatch) -> None:
        """Fold a batch of windows into the totals."""
        if len(w) == 0:
            return
        t = w.t_ns.astype(np.int64)
        self.first_t_ns = int(t[0]) if self.first_t_ns is None else self.first_t_ns
        self.last_t_ns = int(t[-1])
        finite = w.distance_m[np.isfinite(w.distance_m)]
        if finite.size:
            self.distance_m = max(self.distance_m, float(finite.max()))
        with np.errstate(invalid="ignore"):
            mobile = w.v_true_mps >= MOBILE_SPEED_MPS
        stuck = self._stuck(w.v_true_mps, w.v_theoretical_mps)
        mobile &= ~stuck
        force_ok = mobile & w.force_valid
        slip_ok = mobile & w.slip_valid
        self.force_sum_n += float(w.tractive_force_n[force_ok].sum())
        self.slip_sum += float(w.slip[slip_ok].sum())
        self.force_windows.extend(t[force_ok].tolist())
        self.slip_windows.extend(t[slip_ok].tolist())
        self.stuck_windows += int(stuck.sum())
        codes, counts = np.unique(w.verdict, return_counts=True)
        for code, count in zip(codes, counts, strict=True):
            self.verdicts[VERDICTS[int(code)]] += int(count)

    def _stuck(self, v_true: np.ndarray, v_wheel: np.ndarray) -> np.ndarray:
        """Windows inside a spell of spinning in place long enough to be a stuck event (counted).

        Spinning: the wheel turns while the ground speed is below 0.1 m/s, or the radar has no lock
        after the vehicle had slowed below 1 m/s (the radar loses lock below about 0.5 km/h; a dropout
        at speed is not a stand).
        """
        need = max(round(STUCK_MIN_S / self.period_s), 1)
        stuck = np.zeros(v_true.size, bool)
        for i, (v, wheel) in enumerate(zip(v_true.tolist(), v_wheel.tolist(), strict=True)):
            if v == v:  # a valid ground speed
                self._moved |= v >= MOBILE_SPEED_MPS
                self._last_speed = v
                standing = v < STUCK_SPEED_MPS
            else:
                standing = self._last_speed < STUCK_APPROACH_MPS
            spinning = standing and wheel >= MOBILE_SPEED_MPS and self._moved
            self._spin_windows = self._spin_windows + 1 if spinning else 0
            if self._spin_windows == need:
                self.stuck_events += 1
            stuck[i] = self._spin_windows >= need
        return stuck

    @property
    def verdict(self) -> str:
        known = {k: v for k, v in self.verdicts.items() if k != "unknown" and v}
        return max(known, key=lambda k: known[k]) if known else "unknown"

    def as_dict(
        self, stats: BusStatistics, variability_pct: float, recording: str | None, frames_late: int = 0
    ) -> dict:
        """The summary as the JSON object of ``lgp30 run --json`` (without ``truth``).

        ``frames_late``: frames decoded after the windows they fall in had closed (not in those windows).
        """
        duration = 0.0 if self.first_t_ns is None else (self.last_t_ns - self.first_t_ns) / 1e9
        n_force, n_slip = len(self.force_windows), len(self.slip_windows)
        return {
            "frames_received": stats.received,
            "frames_decoded": stats.decoded,
            "frames_lost": stats.lost_total,
            "frames_rejected": stats.rejected_total,
            "rejected_by_reason": dict(stats.rejected),
            "lost_by_message": dict(stats.lost),
            "error_frames": stats.error_frames,
            "queue_overflow": stats.queue_overflow,
            "frames_late": frames_late,
            "distance_m": round(self.distance_m, 3),
            "duration_s": round(duration, 3),
            "tractive_force_kn_mean": _round(self.force_sum_n / n_force / 1e3 if n_force else math.nan, 4),
            "slip_mean": _round(self.slip_sum / n_slip if n_slip else math.nan, 5),
            "model_variability_pct": _round(variability_pct, 3),
            "stuck_events": self.stuck_events,
            "stuck_time_s": round(self.stuck_windows * self.period_s, 3),
            "windows_mobile": n_force,
            "verdict": self.verdict,
            "verdict_windows": dict(self.verdicts),
            "recording": recording,
        }


def _round(x: float, digits: int) -> float | None:
    return None if not math.isfinite(x) else round(x, digits)


#: counters the table shows only when something happened: summary key -> label
_IF_ANY = {"error_frames": "error frames", "queue_overflow": "queue overflow", "frames_late": "frames late"}


def _identification_rows(summary: dict) -> list[tuple[str, str]]:
    """The identified soil quantities (value and 95 % interval) and the adequacy sentence."""
    identified, adequacy = summary.get("identified"), summary.get("adequacy")
    if identified is None or adequacy is None:
        return []
    rows = [
        (f"identified {name}", f"{p['value']:.4g} {p['unit']} (95 % CI {lo:.4g}-{hi:.4g})")
        for name, p in identified["parameters"].items()
        for lo, hi in [p["ci95"]]
    ]
    return [*rows, ("model adequacy", adequacy["statement"])]


def format_table(summary: dict) -> str:
    """A human-readable table of the summary (error frames, overflow and late frames when any)."""

    def fmt(v: object, unit: str = "") -> str:
        return "n/a" if v is None else f"{v}{unit}"

    rows = [
        ("distance", fmt(summary["distance_m"], " m")),
        ("duration", fmt(summary["duration_s"], " s")),
        ("frames received", fmt(summary["frames_received"])),
        ("frames lost", fmt(summary["frames_lost"])),
        ("frames rejected", fmt(summary["frames_rejected"])),
        *[(label, fmt(summary[key])) for key, label in _IF_ANY.items() if summary.get(key)],
        ("mean tractive force", fmt(summary["tractive_force_kn_mean"], " kN")),
        (
            "mean slip",
            fmt(None if summary["slip_mean"] is None else round(100 * summary["slip_mean"], 2), " %"),
        ),
        ("model variability", fmt(summary["model_variability_pct"], " %")),
        *_identification_rows(summary),
        ("stuck events", fmt(summary["stuck_events"])),
        ("verdict", fmt(summary["verdict"])),
        ("recording", fmt(summary["recording"])),
    ]
    truth = summary.get("truth")
    if truth:
        rows.append(("truth: mean tractive force", fmt(truth["tractive_force_kn_mean"], " kN")))
        slip = truth["slip_mean"]
        rows.append(("truth: mean slip", fmt(None if slip is None else round(100 * slip, 2), " %")))
    width = max(len(k) for k, _ in rows)
    return "\n".join(f"{k:<{width}}  {v}" for k, v in rows)
