"""The run summary: running totals over the logger's windows, as a table or one JSON object."""

from __future__ import annotations

import math
from array import array
from dataclasses import dataclass, field

import numpy as np

from daq.mobility import MOVING_SPEED_MPS, MeasuredMobility, RunMobility
from daq.records import VERDICTS, BusStatistics, WindowBatch

_IMMOBILE = VERDICTS.index("immobile")


@dataclass
class SummaryAccumulator:
    """Running totals of the windows; identical for a live run and its offline analysis.

    Means of tractive force and slip are over the windows that move (true speed >= 0.3 m/s), are
    not in a stand (measured verdict ``immobile``, :mod:`daq.mobility`) and have a valid value, as
    the papers exclude starting, stopping and stuck time. Both verdicts are counted per window.

    Parameters
    ----------
    period_s : float
        Window period [s].
    first_t_ns : int, optional
        End time of the first window [ns].
    last_t_ns : int, optional
        End time of the last window [ns].
    distance_m : float, optional
        Largest radar distance so far [m].
    force_sum_n : float, optional
        Sum of the tractive force over the windows counted [N].
    slip_sum : float, optional
        Sum of the slip over the windows counted [-].
    force_windows : array.array, optional
        End times [ns] of the windows counted in the force mean (compact: 8 bytes a window).
    slip_windows : array.array, optional
        End times [ns] of the windows counted in the slip mean.
    verdicts : dict of str to int, optional
        Windows per model verdict.
    measured_verdicts : dict of str to int, optional
        Windows per measured verdict.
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
    verdicts: dict[str, int] = field(default_factory=lambda: dict.fromkeys(VERDICTS, 0))
    measured_verdicts: dict[str, int] = field(default_factory=lambda: dict.fromkeys(VERDICTS, 0))

    def add(self, w: WindowBatch) -> None:
        """Fold a batch of windows into the totals.

        Parameters
        ----------
        w : daq.records.WindowBatch
            The windows.
        """
        if len(w) == 0:
            return
        t = w.t_ns.astype(np.int64)
        self.first_t_ns = int(t[0]) if self.first_t_ns is None else self.first_t_ns
        self.last_t_ns = int(t[-1])
        finite = w.distance_m[np.isfinite(w.distance_m)]
        if finite.size:
            self.distance_m = max(self.distance_m, float(finite.max()))
        stuck = w.measured_verdict == _IMMOBILE
        with np.errstate(invalid="ignore"):
            moving = (w.v_true_mps >= MOVING_SPEED_MPS) & ~stuck
        force_ok = moving & w.force_valid
        slip_ok = moving & w.slip_valid
        self.force_sum_n += float(w.tractive_force_n[force_ok].sum())
        self.slip_sum += float(w.slip[slip_ok].sum())
        self.force_windows.extend(t[force_ok].tolist())
        self.slip_windows.extend(t[slip_ok].tolist())
        for column, counts in ((w.verdict, self.verdicts), (w.measured_verdict, self.measured_verdicts)):
            codes, n = np.unique(column, return_counts=True)
            for code, count in zip(codes, n, strict=True):
                counts[VERDICTS[int(code)]] += int(count)

    def as_dict(
        self,
        stats: BusStatistics,
        variability_pct: float,
        recording: str | None,
        measured: MeasuredMobility,
        model: RunMobility,
        frames_late: int = 0,
    ) -> dict:
        """The summary as the JSON object of ``lgp30 run --json`` (without ``truth``).

        Parameters
        ----------
        stats : bridge.frames.BusStatistics
            The bus statistics of the run.
        variability_pct : float
            The model's variability over the run [%].
        recording : str or None
            The recording's file.
        measured : daq.mobility.MeasuredMobility
            The run's measured mobility (its stands are the stuck events).
        model : daq.mobility.RunMobility
            The model's run verdict.
        frames_late : int, optional
            Frames decoded after the windows they fall in had closed (not in those windows).

        Returns
        -------
        dict
            The summary.
        """
        run = measured.run()
        duration = 0.0 if self.first_t_ns is None else (self.last_t_ns - self.first_t_ns) / 1e9
        n_force, n_slip = len(self.force_windows), len(self.slip_windows)
        return {
            "frames_received": stats.received,
            "frames_decoded": stats.decoded,
            "frames_lost": stats.lost_total,
            "counter_gaps_unresolved": stats.unresolved_total,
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
            "stuck_events": measured.stuck_events,
            "stuck_time_s": round(measured.stuck_windows * self.period_s, 3),
            "windows_with_force": n_force,
            "windows_with_slip": n_slip,
            "mobility": {
                "measured": run.verdict,
                "model": model.verdict,
                "agree": run.verdict == model.verdict != "unknown",
                "reasons": {"measured": run.reasons, "model": model.reasons},
                "windows": {"measured": dict(self.measured_verdicts), "model": dict(self.verdicts)},
            },
            "recording": recording,
        }


def path_progress(distance_m: float | None, path_length_m: float) -> float | None:
    """The logger's distance as a fraction of the path.

    The radar count has no sign: a driver who reverses adds to it.

    Parameters
    ----------
    distance_m : float or None
        The logger's distance [m].
    path_length_m : float
        Length of the path [m].

    Returns
    -------
    float or None
        The fraction [-], None without a distance.
    """
    return None if distance_m is None else round(distance_m / path_length_m, 4)


def _pct(fraction: float | None) -> str:
    return "n/a" if fraction is None else f"{100 * fraction:.1f} %"


def _round(x: float, digits: int) -> float | None:
    return None if not math.isfinite(x) else round(x, digits)


#: counters the table shows only when something happened: summary key -> label
_IF_ANY = {
    "counter_gaps_unresolved": "counter gaps unresolved",
    "error_frames": "error frames",
    "queue_overflow": "queue overflow",
    "frames_late": "frames late",
}


def _mobility_rows(mobility: dict) -> list[tuple[str, str]]:
    """Measured and model mobility with their reasons, and whether they agree."""
    if "measured" not in mobility:
        return []
    rows = []
    for key, label in (("measured", "mobility (measured)"), ("model", "mobility (model)")):
        reasons = "; ".join(mobility["reasons"][key])
        rows.append((label, f"{mobility[key]}: {reasons}" if reasons else mobility[key]))
    rows.append(("mobility agree", "yes" if mobility["agree"] else "no"))
    return rows


def _setup_rows(setup: dict | None) -> list[tuple[str, str]]:
    """The model set-up the live comparison used: load per patch, tyre geometry, critical sinkage."""
    if not setup:
        return []
    return [
        (
            "model set-up",
            f"W/{setup['n_patches']} = {setup['load_per_patch_n'] / 1e3:.2f} kN per patch, "
            f"deflection {setup['deflection_m']} m, width {setup['width_m']} m, "
            f"contact length {setup['contact_length_m']} m, critical sinkage {setup['critical_sinkage_m']} m",
        )
    ]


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
    """A human-readable table of the summary.

    Unresolved counter gaps, error frames, overflow and late frames are shown when any.

    Parameters
    ----------
    summary : dict
        The summary (:meth:`SummaryAccumulator.as_dict`, with what the command adds).

    Returns
    -------
    str
        The table, one line per row.
    """

    def fmt(v: object, unit: str = "") -> str:
        return "n/a" if v is None else f"{v}{unit}"

    rows = [
        ("distance", fmt(summary["distance_m"], " m")),
        ("duration", fmt(summary["duration_s"], " s")),
        *([("stopped", str(summary["stop_reason"]))] if "stop_reason" in summary else []),
        *([("path progress", _pct(summary["path_progress"]))] if "path_progress" in summary else []),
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
        *_mobility_rows(summary.get("mobility", {})),
        *_setup_rows(summary.get("model_setup")),
        ("recording", fmt(summary["recording"])),
    ]
    truth = summary.get("truth")
    if truth:
        rows.append(("truth: mean tractive force", fmt(truth["tractive_force_kn_mean"], " kN")))
        slip = truth["slip_mean"]
        rows.append(("truth: mean slip", fmt(None if slip is None else round(100 * slip, 2), " %")))
        if "path_progress" in truth:
            rows.append(("truth: path progress", _pct(truth["path_progress"])))
    width = max(len(k) for k, _ in rows)
    return "\n".join(f"{k:<{width}}  {v}" for k, v in rows)
