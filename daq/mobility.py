"""Mobility from the measurement alone: per window (a sliding rule) and per run, with reasons.

The rule (documented in ``docs/logger.md``, "Measured mobility"), from true speed, theoretical
speed and radar distance only, never the model:

Per window
    ``immobile`` inside a stand: the wheel turns (theoretical speed >= 0.3 m/s) while the ground
    speed is below 0.1 m/s (or the radar has lost lock after the vehicle slowed below 1 m/s), for
    at least 1 s, after the vehicle first moved; ``at_risk`` while spinning in place for less than
    that, or when the slip over the trailing 5 s, ``1 - sum v_true / sum v_theoretical`` over its
    windows with a valid slip, exceeds the critical slip (40 %, P2); ``mobile`` when that
    trailing slip is at most 40 %; ``unknown`` otherwise (not driven yet, no valid speeds).
Per run
    ``immobile`` when the run ended short of its path (radar distance below 95 % of the path
    length) after standing at least once; else ``at_risk`` when it stood at all, ended short of its
    path, or its trailing slip exceeded 40 % over at least 10 % of the distance covered; else
    ``mobile``; ``unknown`` without a single judged window.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view

from daq.records import VERDICT_CODE
from model.parameters import limits

#: Below this true speed, with the wheel turning, a window counts as spinning in place [m/s].
STUCK_SPEED_MPS = 0.1
#: Spinning in place for at least this long, after the vehicle has moved, is a stand [s].
STUCK_MIN_S = 1.0
#: Without radar lock, a window counts as standing only if the last ground speed was below this [m/s].
STUCK_APPROACH_MPS = 1.0
#: Moving (true speed) and driven (theoretical speed) from this speed on [m/s].
MOVING_SPEED_MPS = 0.3
#: The trailing horizon of the sliding slip [s].
HORIZON_S = 5.0
#: A run covered its path when the radar distance reaches this share of the path length.
PATH_COVERED_SHARE = 0.95
#: A run is at risk when its slip exceeds the critical slip over this share of the distance covered.
SLIP_PATH_SHARE = 0.10


@dataclass(frozen=True)
class RunMobility:
    """A run's mobility verdict and the reasons for it (short strings with numbers).

    Parameters
    ----------
    verdict : str
        One of ``VERDICTS``.
    reasons : list of str
        The reasons for it.
    """

    verdict: str
    reasons: list[str]


class MeasuredMobility:
    """Per-window measured verdicts, streamed, and the run's verdict; see the module docstring.

    Parameters
    ----------
    period_s : float
        Window period [s].
    path_length_m : float
        Length of the test path [m].
    """

    def __init__(self, period_s: float, path_length_m: float) -> None:
        self.period_s = period_s
        self.path_length_m = path_length_m
        self.critical_slip = limits().critical_slip
        self._horizon = max(round(HORIZON_S / period_s), 1)
        self._need = max(round(STUCK_MIN_S / period_s), 1)
        self._moved = False
        self._spin_windows = 0
        self._last_speed = 0.0
        self._last_distance = 0.0
        self._true_tail = np.zeros(self._horizon - 1)  # the windows before the first: not driven
        self._theo_tail = np.zeros(self._horizon - 1)
        self.stuck_events = 0
        self.stuck_windows = 0
        self.distance_m = 0.0
        self.duration_windows = 0
        self.judged_windows = 0
        self.over_slip_distance_m = 0.0
        self.peak_slip = float("nan")

    def classify(self, rows: dict[str, np.ndarray]) -> np.ndarray:
        """Measured verdict codes of windows ``rows``, in order across calls.

        Parameters
        ----------
        rows : dict of str to numpy.ndarray
            Window columns ``v_true_mps``, ``v_theoretical_mps``, ``slip_valid``, ``distance_m``.

        Returns
        -------
        numpy.ndarray
            Verdict codes (uint8 into VERDICTS), one per window.
        """
        v_true, v_theo = rows["v_true_mps"], rows["v_theoretical_mps"]
        stuck, spinning = self._stands(v_true, v_theo)
        slip = self._trailing_slip(
            np.where(rows["slip_valid"], v_true, 0.0), np.where(rows["slip_valid"], v_theo, 0.0)
        )
        with np.errstate(invalid="ignore"):
            over = slip > self.critical_slip
        codes = np.full(v_true.size, VERDICT_CODE["unknown"], np.uint8)
        codes[np.isfinite(slip)] = VERDICT_CODE["mobile"]
        codes[over | spinning] = VERDICT_CODE["at_risk"]
        codes[stuck] = VERDICT_CODE["immobile"]
        self._fold(rows["distance_m"], slip, over, stuck, codes)
        return codes

    def _stands(self, v_true: np.ndarray, v_wheel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Windows inside a stand (counted in :attr:`stuck_events`), and windows spinning in place."""
        stuck = np.zeros(v_true.size, bool)
        spinning = np.zeros(v_true.size, bool)
        for i, (v, wheel) in enumerate(zip(v_true.tolist(), v_wheel.tolist(), strict=True)):
            if v == v:  # a valid ground speed
                self._moved |= v >= MOVING_SPEED_MPS
                self._last_speed = v
                standing = v < STUCK_SPEED_MPS
            else:
                standing = self._last_speed < STUCK_APPROACH_MPS
            spinning[i] = standing and wheel >= MOVING_SPEED_MPS and self._moved
            self._spin_windows = self._spin_windows + 1 if spinning[i] else 0
            if self._spin_windows == self._need:
                self.stuck_events += 1
            stuck[i] = self._spin_windows >= self._need
        return stuck, spinning

    def _trailing_slip(self, v_true: np.ndarray, v_theo: np.ndarray) -> np.ndarray:
        """1 - sum v_true / sum v_theo over the trailing horizon (NaN where not driven). Each sum
        adds the same values in the same order however the windows are batched."""
        true = np.concatenate((self._true_tail, v_true))
        theo = np.concatenate((self._theo_tail, v_theo))
        keep = self._horizon - 1
        self._true_tail, self._theo_tail = true[true.size - keep :], theo[theo.size - keep :]
        s_true = sliding_window_view(true, self._horizon).sum(axis=1)
        s_theo = sliding_window_view(theo, self._horizon).sum(axis=1)
        driven = s_theo >= MOVING_SPEED_MPS * self._horizon / 2  # mean wheel speed of half 0.3 m/s
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(driven, 1.0 - s_true / s_theo, np.nan)

    def _fold(
        self, distance: np.ndarray, slip: np.ndarray, over: np.ndarray, stuck: np.ndarray, codes
    ) -> None:
        """Run totals: distance (and that covered at over-critical slip), judged windows, peak slip."""
        d = np.fmax.accumulate(np.concatenate(([self._last_distance], np.nan_to_num(distance, nan=0.0))))
        step = np.diff(d)
        self._last_distance = float(d[-1])
        self.distance_m = self._last_distance
        self.over_slip_distance_m += float(step[over].sum())
        self.stuck_windows += int(stuck.sum())
        self.duration_windows += int(codes.size)
        self.judged_windows += int(np.count_nonzero(codes != VERDICT_CODE["unknown"]))
        if np.isfinite(slip).any():
            self.peak_slip = float(np.fmax(self.peak_slip, np.nanmax(slip)))

    def run(self) -> RunMobility:
        """The run's verdict and its reasons; see the module docstring.

        Returns
        -------
        RunMobility
            Verdict and reasons.
        """
        if not self.judged_windows:
            return RunMobility("unknown", ["no window with valid speeds"])
        covered = self.distance_m >= PATH_COVERED_SHARE * self.path_length_m
        duration = self.duration_windows * self.period_s
        share = self.over_slip_distance_m / self.distance_m if self.distance_m > 0 else 0.0
        crit = round(100 * self.critical_slip)
        path = f"covered {self.distance_m:.0f} m of the {self.path_length_m:.0f} m path in {duration:.0f} s"
        reasons = [
            path if covered else path + " before the run ended",
            _stood(self.stuck_events),
        ]
        if np.isfinite(self.peak_slip):
            reasons.append(
                f"slip > {crit} % critical ({HORIZON_S:g} s trailing; peak {100 * self.peak_slip:.0f} %) "
                f"for {100 * share:.0f} % of the path"
            )
        if not covered and self.stuck_events:
            verdict = "immobile"
        elif self.stuck_events or not covered or share >= SLIP_PATH_SHARE:
            verdict = "at_risk"
        else:
            verdict = "mobile"
        return RunMobility(verdict, reasons)


def _stood(events: int) -> str:
    return {0: "never stood", 1: "stood once"}.get(events, f"stood {events} times")
