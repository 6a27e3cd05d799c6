"""Doppler ground-speed radar: square-wave pulses proportional to true ground speed (DBC RadarSpeed).

Model (docs/instruments.md section 2; instruments.md section 4): the output frequency is
f = n_m |v| s (1 + e(t)) [Hz], with n_m the pulses per metre (130, ISO 11786), the scale error
s = (1 + c) cos(theta + delta) / cos(theta) (calibration error c, mounting angle theta, mounting error
delta), and e(t) an Ornstein-Uhlenbeck relative speed noise (beam spread). Edges come from the
travelled distance |dx| n_m s (1 + e) with a timing jitter. No output (SignalValid 0) below the lock
speed or during a dropout (random, a Poisson process of exponential durations, or injected).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Final

import numpy as np

from model.errors import ParameterError
from model.native_math import round_half_even
from model.record import Record
from sensors.config import bounded, check_bounds, check_order, load_params
from sensors.faults import switch_fault
from sensors.noise import NormalStream, OrnsteinUhlenbeck
from sensors.pulses import PhaseEdges, PulseInput

if TYPE_CHECKING:
    from model.plant.truth import Truth

SECTION = "radar"
#: faults of :meth:`DopplerRadar.inject`: the radar loses its signal (no pulses, SignalValid 0)
FAULTS = ("dropout",)
_KMH = 1 / 3.6


@dataclass(frozen=True, slots=True)
class RadarParams:
    """Radar constant, scale errors, noise, lock speed and dropouts (units in the names).

    Parameters
    ----------
    pulses_per_m : float
        Radar constant n_m [1/m] (130, ISO 11786).
    mount_angle_deg : float
        Nominal depression angle theta [deg], in (0, 90).
    mount_angle_error_deg : float
        Mounting error delta [deg]; theta + delta must lie in (0, 90).
    calibration_error : float
        Calibration error c (relative).
    speed_noise_rms : float
        Stationary rms of the relative speed noise e(t).
    speed_noise_correlation_time_s : float
        Correlation time of e(t) [s].
    edge_jitter_s : float
        RMS timing jitter of an edge [s].
    lock_speed_kmh : float
        Speed below which the radar has no lock [km/h].
    quality_at_lock_pct : float
        Quality at the lock speed [%].
    full_quality_speed_kmh : float
        Speed at which the quality reaches 100 % [km/h], above the lock speed.
    dropout_rate_per_s : float
        Rate of the random dropouts (Poisson starts) [1/s].
    dropout_mean_duration_s : float
        Mean duration of a dropout (exponential) [s].
    """

    pulses_per_m: float = bounded(ge=1.0, le=10_000.0)
    mount_angle_deg: float = bounded(gt=0.0, lt=90.0)
    mount_angle_error_deg: float = bounded(gt=-30.0, lt=30.0)
    calibration_error: float = bounded(gt=-0.5, lt=0.5)
    speed_noise_rms: float = bounded(ge=0.0, lt=0.5)
    speed_noise_correlation_time_s: float = bounded(ge=1e-4, le=3600.0)
    edge_jitter_s: float = bounded(ge=0.0, lt=1e-3)
    lock_speed_kmh: float = bounded(ge=0.0, le=60.0)
    quality_at_lock_pct: float = bounded(ge=0.0, le=100.0)
    full_quality_speed_kmh: float = bounded(gt=0.0, le=100.0)
    dropout_rate_per_s: float = bounded(ge=0.0, le=1000.0)
    dropout_mean_duration_s: float = bounded(ge=1e-4, le=3600.0)

    def __post_init__(self) -> None:
        check_bounds(self, SECTION)
        if not 0.0 < self.mount_angle_deg + self.mount_angle_error_deg < 90.0:
            raise ParameterError(
                f"{SECTION}.mount_angle_error_deg = {self.mount_angle_error_deg!r}: the true angle "
                f"mount_angle_deg + mount_angle_error_deg must lie in (0, 90) deg"
            )
        check_order(self, SECTION, "full_quality_speed_kmh", "must exceed", "lock_speed_kmh")

    @classmethod
    def from_config(cls, path: str | Path | None = None) -> RadarParams:
        """The ``[radar]`` table of ``path`` (default: the packaged instruments.toml).

        Parameters
        ----------
        path : str or pathlib.Path or None
            The instrument TOML file; None for the packaged one.

        Returns
        -------
        RadarParams
            The parameters of the table.
        """
        return load_params(cls, SECTION, path)

    @property
    def scale(self) -> float:
        """Systematic scale of the reading, (1 + c) cos(theta + delta) / cos(theta)."""
        theta = math.radians(self.mount_angle_deg)
        delta = math.radians(self.mount_angle_error_deg)
        return (1.0 + self.calibration_error) * math.cos(theta + delta) / math.cos(theta)


class RadarSpeedReading(Record):
    """DBC message RadarSpeed without Counter: count (wraps 2^16), rate [Hz], edge age [s], quality [%].

    Read-only, built at every read: a :class:`model.record.Record`.

    Parameters
    ----------
    pulse_count : int
        PulseCount: cumulative edges modulo 2^16.
    pulse_rate : float
        PulseRate: 1 / last period [Hz].
    last_edge_age : float
        LastEdgeAge: time since the last edge [s].
    quality : int
        Quality [%], 0 without lock.
    signal_valid : bool
        SignalValid: whether the radar has lock.
    """

    _fields = ("pulse_count", "pulse_rate", "last_edge_age", "quality", "signal_valid")
    __slots__ = _fields

    def __init__(
        self, pulse_count: int, pulse_rate: float, last_edge_age: float, quality: int, signal_valid: bool
    ) -> None:
        self.pulse_count: Final = pulse_count
        self.pulse_rate: Final = pulse_rate
        self.last_edge_age: Final = last_edge_age
        self.quality: Final = quality
        self.signal_valid: Final = signal_valid


class DopplerRadar:
    """The emulated Doppler radar and its counter/timer input.

    Faults (:data:`FAULTS`): ``dropout`` (no pulses, Quality 0, SignalValid 0 while active).

    Parameters
    ----------
    params : RadarParams
        The radar's parameters.
    rng : numpy.random.Generator
        Seeded source, spawned into the speed noise, the edge jitter and the dropouts.

    Attributes
    ----------
    params : RadarParams
        The radar's parameters.
    frequency_hz : float
        The present output frequency [Hz] (0 without lock), fed to the K3GN's F/V conditioner.
    """

    def __init__(self, params: RadarParams, rng: np.random.Generator) -> None:
        self.params = params
        self._scale = params.scale  # fixed for the run; update() needs it every step
        self._lock_speed_mps = params.lock_speed_kmh * _KMH
        self._full_quality_speed_mps = params.full_quality_speed_kmh * _KMH
        noise_rng, jitter_rng, self._dropout_rng = rng.spawn(3)
        self._speed_error = OrnsteinUhlenbeck(
            params.speed_noise_rms, params.speed_noise_correlation_time_s, NormalStream(noise_rng)
        )
        self._input = PulseInput(params.edge_jitter_s, NormalStream(jitter_rng))
        self._edges = PhaseEdges(np.zeros(1), 0.0)
        self._faults: set[str] = set()
        self._last_ns: int | None = None
        self._last_position_m = 0.0
        self._dropout_start_ns = math.inf
        self._dropout_end_ns = -math.inf
        self._locked = False
        self._speed_mps = 0.0  # |true speed| at the latest step, for the quality
        #: the present output frequency [Hz] (0 without lock), fed to the K3GN's F/V conditioner
        self.frequency_hz = 0.0

    def inject(self, fault: str, active: bool) -> None:
        """Switch ``fault`` (one of :data:`FAULTS`) on or off.

        Parameters
        ----------
        fault : str
            The fault's name.
        active : bool
            True to switch it on, False to switch it off.

        Raises
        ------
        model.errors.ParameterError
            If ``fault`` is not one of :data:`FAULTS`.
        """
        switch_fault(self._faults, fault, active, FAULTS, "radar")

    def update(self, t_ns: int, truth: Truth) -> None:
        """Advance to ``t_ns``: count the edges of the distance travelled since the previous step.

        Parameters
        ----------
        t_ns : int
            Time of the physics step [ns], after the previous one.
        truth : model.plant.truth.Truth
            The plant's state at ``t_ns`` (position and true speed).

        Raises
        ------
        model.errors.ParameterError
            If ``t_ns`` is not after the previous step.
        """
        p = self.params
        last_ns = self._last_ns
        if last_ns is None:
            self._dropout_end_ns = float(t_ns)
            step_start_ns = t_ns
            dphase = 0.0
            factor = self._scale * (1.0 + self._speed_error.value)
        elif t_ns <= last_ns:
            raise ParameterError(f"radar update t_ns = {t_ns}: not after the previous step {last_ns}")
        else:
            step_start_ns = last_ns
            factor = self._scale * (1.0 + self._speed_error.step((t_ns - last_ns) * 1e-9))
            dphase = abs(truth.position_m - self._last_position_m) * p.pulses_per_m * factor
        speed = abs(truth.speed_true_mps)
        locked = self._locked = (
            speed >= self._lock_speed_mps and "dropout" not in self._faults and not self._in_dropout(t_ns)
        )
        edges = self._edges.advance(dphase)
        if locked:
            for _, fraction in edges:
                self._input.edge(
                    step_start_ns + round_half_even(fraction * (t_ns - step_start_ns)), step_start_ns, t_ns
                )
        self._last_ns = t_ns
        self._last_position_m = truth.position_m
        self._speed_mps = speed
        self.frequency_hz = speed * p.pulses_per_m * factor if locked else 0.0

    def read(self, t_ns: int) -> RadarSpeedReading:
        """The RadarSpeed signals at ``t_ns`` (edges counted up to the latest physics step).

        Parameters
        ----------
        t_ns : int
            Read time [ns].

        Returns
        -------
        RadarSpeedReading
            The signals in DBC units.
        """
        pulses = self._input.sample(t_ns)
        return RadarSpeedReading(
            pulse_count=pulses.pulse_count,
            pulse_rate=pulses.pulse_rate,
            last_edge_age=pulses.last_edge_age,
            quality=self._quality_pct(self._speed_mps) if self._locked else 0,
            signal_valid=self._locked,
        )

    def _quality_pct(self, speed_mps: float) -> int:
        """Quality rising linearly from quality_at_lock_pct at the lock speed to 100 % at full speed."""
        p = self.params
        lock, full = self._lock_speed_mps, self._full_quality_speed_mps
        share = min(max((speed_mps - lock) / (full - lock), 0.0), 1.0)
        return round_half_even(p.quality_at_lock_pct + (100.0 - p.quality_at_lock_pct) * share)

    def _in_dropout(self, t_ns: int) -> bool:
        """Whether a random dropout covers ``t_ns`` (next one drawn when the last has ended)."""
        p = self.params
        while t_ns >= self._dropout_end_ns:
            if p.dropout_rate_per_s == 0.0:
                self._dropout_start_ns = self._dropout_end_ns = math.inf
                break
            gap_s = self._dropout_rng.exponential(1.0 / p.dropout_rate_per_s)
            self._dropout_start_ns = self._dropout_end_ns + gap_s * 1e9
            self._dropout_end_ns = (
                self._dropout_start_ns + self._dropout_rng.exponential(p.dropout_mean_duration_s) * 1e9
            )
        return self._dropout_start_ns <= t_ns
