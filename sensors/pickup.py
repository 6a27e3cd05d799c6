"""Electromagnetic (variable-reluctance) wheel pickup: tooth pulses behind a comparator (DBC WheelPickup).

Model (docs/instruments.md section 3; instruments.md section 5): a toothed wheel of N teeth turning
at i |omega| (gear ratio i from the toothed wheel to the road wheel) gives the tooth frequency
f = N i |omega| / (2 pi) [Hz] and a p-p amplitude A = k f exp(-(g - g_ref) / g_0) [V] (air gap g).
A comparator arms at A >= A_arm and disarms below A_disarm < A_arm (hysteresis): no pulses at very low
speed. Each tooth edge sits at its nominal pitch plus a fixed pitch error (drawn once), with a timing
jitter.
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
from sensors.noise import NormalStream
from sensors.pulses import PhaseEdges, PulseInput

if TYPE_CHECKING:
    from model.plant.truth import Truth

SECTION = "pickup"
#: faults of :meth:`WheelPickup.inject`: one tooth gives no pulse; the coil is open (no signal)
FAULTS = ("missing_pulse", "open_coil")
#: the DBC's largest Amplitude [V]
MAX_AMPLITUDE_V = 51.0
#: the largest tooth pitch error kept [pitch] (keeps the edges in order)
_MAX_PITCH_ERROR = 0.45


@dataclass(frozen=True, slots=True)
class WheelPickupParams:
    """Toothed wheel, pickup amplitude law, comparator thresholds and timing errors (units in the names).

    Parameters
    ----------
    teeth : int
        Teeth N of the toothed wheel.
    gear_ratio : float
        Gear ratio i: toothed-wheel revolutions per road-wheel revolution.
    amplitude_vpp_per_hz : float
        Amplitude constant k [V p-p / Hz], at the reference air gap.
    air_gap_mm : float
        Air gap g [mm].
    reference_air_gap_mm : float
        Air gap g_ref at which k holds [mm].
    air_gap_decay_mm : float
        Air gap g_0 over which the amplitude falls e-fold [mm].
    arm_threshold_vpp : float
        Comparator arming amplitude A_arm [V p-p].
    disarm_threshold_vpp : float
        Comparator disarming amplitude A_disarm [V p-p], not above A_arm (hysteresis).
    edge_jitter_s : float
        RMS timing jitter of an edge [s].
    tooth_pitch_error_rms : float
        RMS pitch error of a tooth [pitch], drawn once per tooth.
    """

    teeth: int = bounded(ge=1, le=10000)
    gear_ratio: float = bounded(ge=0.01, le=100.0)
    amplitude_vpp_per_hz: float = bounded(ge=1e-6, le=100.0)
    air_gap_mm: float = bounded(ge=1e-3, le=100.0)
    reference_air_gap_mm: float = bounded(ge=1e-3, le=100.0)
    air_gap_decay_mm: float = bounded(ge=1e-3, le=100.0)
    arm_threshold_vpp: float = bounded(ge=1e-6, le=1000.0)
    disarm_threshold_vpp: float = bounded(ge=1e-6, le=1000.0)
    edge_jitter_s: float = bounded(ge=0.0, lt=1e-3)
    tooth_pitch_error_rms: float = bounded(ge=0.0, lt=0.15)

    def __post_init__(self) -> None:
        check_bounds(self, SECTION)
        check_order(self, SECTION, "disarm_threshold_vpp", "must not exceed", "arm_threshold_vpp")

    @classmethod
    def from_config(cls, path: str | Path | None = None) -> WheelPickupParams:
        """The ``[pickup]`` table of ``path`` (default: the packaged instruments.toml).

        Parameters
        ----------
        path : str or pathlib.Path or None
            The instrument TOML file; None for the packaged one.

        Returns
        -------
        WheelPickupParams
            The parameters of the table.
        """
        return load_params(cls, SECTION, path)

    def tooth_frequency_hz(self, wheel_omega_radps: float) -> float:
        """Tooth frequency f = N i |omega| / (2 pi) [Hz].

        Parameters
        ----------
        wheel_omega_radps : float
            Road-wheel angular speed omega [rad/s].

        Returns
        -------
        float
            Tooth frequency f [Hz].
        """
        return self.teeth * self.gear_ratio * abs(wheel_omega_radps) / (2.0 * math.pi)

    def amplitude_vpp(self, frequency_hz: float) -> float:
        """Peak-to-peak pickup voltage A = k f exp(-(g - g_ref) / g_0) [V].

        Parameters
        ----------
        frequency_hz : float
            Tooth frequency f [Hz].

        Returns
        -------
        float
            Amplitude A [V p-p].
        """
        gap = (self.air_gap_mm - self.reference_air_gap_mm) / self.air_gap_decay_mm
        return self.amplitude_vpp_per_hz * frequency_hz * math.exp(-gap)


class WheelPickupReading(Record):
    """DBC message WheelPickup without Counter: count (wraps 2^16), rate [Hz], edge age [s], A [V p-p].

    Read-only, built at every read: a :class:`model.record.Record`.

    Parameters
    ----------
    pulse_count : int
        PulseCount: cumulative tooth edges modulo 2^16.
    pulse_rate : float
        PulseRate: 1 / last period [Hz].
    last_edge_age : float
        LastEdgeAge: time since the last edge [s].
    amplitude : float
        Amplitude: pickup voltage A [V p-p], capped at 51 V.
    armed : bool
        Armed: whether the comparator is armed.
    """

    _fields = ("pulse_count", "pulse_rate", "last_edge_age", "amplitude", "armed")
    __slots__ = _fields

    def __init__(
        self, pulse_count: int, pulse_rate: float, last_edge_age: float, amplitude: float, armed: bool
    ) -> None:
        self.pulse_count: Final = pulse_count
        self.pulse_rate: Final = pulse_rate
        self.last_edge_age: Final = last_edge_age
        self.amplitude: Final = amplitude
        self.armed: Final = armed


class WheelPickup:
    """The emulated wheel pickup, its comparator and counter/timer input.

    Faults (:data:`FAULTS`): ``missing_pulse`` (tooth 0 gives no pulse: teeth - 1 pulses per
    revolution), ``open_coil`` (amplitude 0, never armed, no pulses).

    Parameters
    ----------
    params : WheelPickupParams
        The pickup's parameters.
    rng : numpy.random.Generator
        Seeded source, spawned into the pitch errors and the edge jitter.

    Attributes
    ----------
    params : WheelPickupParams
        The pickup's parameters.
    """

    def __init__(self, params: WheelPickupParams, rng: np.random.Generator) -> None:
        self.params = params
        pitch_rng, jitter_rng = rng.spawn(2)
        pitch = params.tooth_pitch_error_rms * pitch_rng.standard_normal(params.teeth)
        self._pitch_error = np.clip(pitch - pitch.mean(), -_MAX_PITCH_ERROR, _MAX_PITCH_ERROR)
        self._input = PulseInput(params.edge_jitter_s, NormalStream(jitter_rng))
        self._teeth_per_rad = params.teeth * params.gear_ratio / (2.0 * math.pi)
        self._edges: PhaseEdges | None = None
        self._faults: set[str] = set()
        self._last_ns: int | None = None
        self._last_angle_rad = 0.0
        self._amplitude = 0.0
        self._armed = False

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
        switch_fault(self._faults, fault, active, FAULTS, "pickup")

    def update(self, t_ns: int, truth: Truth) -> None:
        """Advance to ``t_ns``: comparator state from the amplitude, then the tooth edges passed.

        Parameters
        ----------
        t_ns : int
            Time of the physics step [ns], after the previous one.
        truth : model.plant.truth.Truth
            The plant's state at ``t_ns`` (wheel angle and angular speed).

        Raises
        ------
        model.errors.ParameterError
            If ``t_ns`` is not after the previous step.
        """
        p = self.params
        last_ns = self._last_ns
        if last_ns is not None and t_ns <= last_ns:
            raise ParameterError(f"pickup update t_ns = {t_ns}: not after the previous step {last_ns}")
        open_coil = "open_coil" in self._faults
        self._amplitude = 0.0 if open_coil else p.amplitude_vpp(p.tooth_frequency_hz(truth.wheel_omega_radps))
        threshold = p.disarm_threshold_vpp if self._armed else p.arm_threshold_vpp
        armed = self._armed = self._amplitude >= threshold and not open_coil
        angle = truth.wheel_angle_rad
        if self._edges is None or last_ns is None:  # the first step sets the phase
            self._edges = PhaseEdges(self._pitch_error, angle * self._teeth_per_rad)
        else:
            edges = self._edges.advance(abs(angle - self._last_angle_rad) * self._teeth_per_rad)
            if armed:
                missing_pulse = "missing_pulse" in self._faults
                for tooth, fraction in edges:
                    if not (missing_pulse and tooth % p.teeth == 0):
                        t_edge = last_ns + round_half_even(fraction * (t_ns - last_ns))
                        self._input.edge(t_edge, last_ns, t_ns)
        self._last_ns = t_ns
        self._last_angle_rad = angle

    def read(self, t_ns: int) -> WheelPickupReading:
        """The WheelPickup signals at ``t_ns`` (edges counted up to the latest physics step).

        Parameters
        ----------
        t_ns : int
            Read time [ns].

        Returns
        -------
        WheelPickupReading
            The signals in DBC units.
        """
        pulses = self._input.sample(t_ns)
        return WheelPickupReading(
            pulse_count=pulses.pulse_count,
            pulse_rate=pulses.pulse_rate,
            last_edge_age=pulses.last_edge_age,
            amplitude=min(self._amplitude, MAX_AMPLITUDE_V),
            armed=self._armed,
        )
