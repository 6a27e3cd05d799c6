"""Hub torque transducer: shaft shear -> 4-arm bridge -> amplifier and low-pass -> 24-bit ADC counts.

The chain (docs/instruments.md section 1; instruments.md 3.1-3.2):

- shear stress of the hub section, tau = 16 T D / (pi (D^4 - d^4)) [Pa] (d = 0: solid shaft);
- strain at +-45 deg, eps45 = tau / (2 G);
- the bridge of two +-45 deg rosettes (arms R(1 +- k eps45)), solved as a circuit, so that
  Vout/Vex = k eps45, a shunt Rs across one arm adds R / (2R + 4Rs), and an open or shorted arm shows
  in the excitation current Vex / R_bridge (x0.5 or x1.5);
- zero offset, temperature zero drift and amplifier noise referred to the bridge [uV/V];
- amplifier gain (with a gain drift per K), Butterworth low-pass discretised at the physics step,
  output rails; ADC of 24 bits over +-AdcFullScale, clipping flagged as Overrange.

The paper's "20.04 mV/V per N·m" is read as the end-to-end sensitivity of such a chain [mV of
amplifier output per N·m]; see :func:`chain_sensitivity_v_per_nm` and docs/instruments.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import TYPE_CHECKING, Final

import numpy as np

from model.errors import ParameterError
from model.native_math import round_half_even
from model.record import Record
from sensors.config import bounded, check_bounds, check_order, load_params
from sensors.faults import switch_fault
from sensors.noise import NormalStream, OrnsteinUhlenbeck

if TYPE_CHECKING:
    from model.plant.truth import Truth

SECTION = "torque"
#: faults of :meth:`TorqueTransducer.inject`: an open or a shorted bridge arm, a saturated amplifier
FAULTS = ("open_arm", "short_arm", "saturation")
#: ADC counts per full scale (signed 24 bits: -2^23 .. 2^23 - 1)
ADC_HALF_RANGE: Final = 1 << 23
#: an open bridge arm, as a resistance [Ohm]
_OPEN_OHM: Final = 1e15


@dataclass(frozen=True, slots=True)
class TorqueTransducerParams:
    """Hub section, bridge, amplifier, ADC and drift of the torque chain (units in the names).

    Parameters
    ----------
    shaft_outer_diameter_m : float
        Outer diameter D of the hub section [m].
    shaft_inner_diameter_m : float
        Inner diameter d [m], below D (0: solid shaft).
    shear_modulus_pa : float
        Shear modulus G of the shaft [Pa].
    gauge_factor : float
        Gauge factor k of the strain gauges.
    gauge_resistance_ohm : float
        Arm resistance R [Ohm].
    excitation_v : float
        Bridge excitation Vex [V].
    amplifier_gain : int
        Amplifier gain G_a.
    filter_cutoff_hz : float
        Low-pass -3 dB cut-off [Hz], below half the physics rate.
    filter_order : int
        Low-pass order: 1 (first order) or 2 (Butterworth).
    amplifier_rail_v : float
        Amplifier output rails +-[V].
    adc_full_scale_v : float
        ADC input full scale +-AdcFullScale [V].
    zero_offset_uv_per_v : float
        Zero offset referred to the bridge [uV/V].
    noise_uv_per_v_rms : float
        Amplifier noise referred to the bridge, rms at the output (filter bandwidth) [uV/V].
    zero_drift_uv_per_v_per_k : float
        Zero drift with the hub temperature [uV/V/K].
    gain_drift_ppm_per_k : float
        Gain drift with the hub temperature [ppm/K].
    reference_temperature_c : float
        Calibration temperature T_ref [degC].
    ambient_temperature_c : float
        Ambient, the hub temperature at t = 0 [degC].
    warmup_rise_k : float
        Warm-up rise of the hub temperature [K].
    warmup_time_constant_s : float
        Warm-up time constant tau_w [s].
    temperature_fluctuation_k_rms : float
        RMS of the Ornstein-Uhlenbeck temperature fluctuation [K].
    temperature_correlation_time_s : float
        Correlation time of that fluctuation [s].
    shunt_resistance_ohm : float
        Shunt-calibration resistor Rs [Ohm].
    excitation_current_min_ratio : float
        Lower end of the ExcitationFault window, as a fraction of Vex / R.
    excitation_current_max_ratio : float
        Upper end of that window, as a fraction of Vex / R.
    """

    shaft_outer_diameter_m: float = bounded(ge=1e-3, le=1.0)
    shaft_inner_diameter_m: float = bounded(ge=0.0, le=1.0)
    shear_modulus_pa: float = bounded(ge=1e9, le=1e12)
    gauge_factor: float = bounded(ge=0.5, le=200.0)
    gauge_resistance_ohm: float = bounded(ge=10.0, le=1e5)
    excitation_v: float = bounded(gt=0.0, le=13.107)
    amplifier_gain: int = bounded(ge=1, le=65535)
    filter_cutoff_hz: float = bounded(gt=0.0, le=65535.0)
    filter_order: int = bounded(ge=1, le=2)
    amplifier_rail_v: float = bounded(ge=1.0, le=100.0)
    adc_full_scale_v: float = bounded(gt=0.0, le=25.5)
    zero_offset_uv_per_v: float = bounded(gt=-1e5, lt=1e5)
    noise_uv_per_v_rms: float = bounded(ge=0.0, le=1e5)
    zero_drift_uv_per_v_per_k: float = bounded(ge=-1e4, le=1e4)
    gain_drift_ppm_per_k: float = bounded(gt=-1e4, lt=1e4)
    reference_temperature_c: float = bounded(ge=-60.0, le=150.0)
    ambient_temperature_c: float = bounded(ge=-60.0, le=150.0)
    warmup_rise_k: float = bounded(ge=-100.0, le=100.0)
    warmup_time_constant_s: float = bounded(ge=1e-3, le=86_400.0)
    temperature_fluctuation_k_rms: float = bounded(ge=0.0, le=100.0)
    temperature_correlation_time_s: float = bounded(ge=1e-3, le=86_400.0)
    shunt_resistance_ohm: float = bounded(ge=1.0, le=1e9)
    excitation_current_min_ratio: float = bounded(gt=0.0, lt=1.0)
    excitation_current_max_ratio: float = bounded(gt=1.0, le=100.0)

    def __post_init__(self) -> None:
        check_bounds(self, SECTION)
        check_order(self, SECTION, "shaft_inner_diameter_m", "must be below", "shaft_outer_diameter_m")

    @classmethod
    def from_config(cls, path: str | Path | None = None) -> TorqueTransducerParams:
        """The ``[torque]`` table of ``path`` (default: the packaged instruments.toml).

        Parameters
        ----------
        path : str or pathlib.Path or None
            The instrument TOML file; None for the packaged one.

        Returns
        -------
        TorqueTransducerParams
            The parameters of the table.
        """
        return load_params(cls, SECTION, path)


class TorqueBridgeReading(Record):
    """DBC message TorqueBridge without Counter: counts, flags, excitation sense [V] and current [mA].

    Read-only, built at every physics step: a :class:`model.record.Record`.

    Parameters
    ----------
    bridge_counts : int
        BridgeCounts: signed 24-bit ADC counts.
    overrange : bool
        Overrange: the ADC clipped.
    shunt_cal_active : bool
        ShuntCalActive: the shunt-calibration resistor is switched in.
    excitation_fault : bool
        ExcitationFault: the excitation current lies outside its window.
    excitation_sense : float
        ExcitationSense: Vex at the bridge [V].
    excitation_current : float
        ExcitationCurrent: Vex / R_bridge [mA].
    """

    _fields = (
        "bridge_counts",
        "overrange",
        "shunt_cal_active",
        "excitation_fault",
        "excitation_sense",
        "excitation_current",
    )
    __slots__ = _fields

    def __init__(
        self,
        bridge_counts: int,
        overrange: bool,
        shunt_cal_active: bool,
        excitation_fault: bool,
        excitation_sense: float,
        excitation_current: float,
    ) -> None:
        self.bridge_counts: Final = bridge_counts
        self.overrange: Final = overrange
        self.shunt_cal_active: Final = shunt_cal_active
        self.excitation_fault: Final = excitation_fault
        self.excitation_sense: Final = excitation_sense
        self.excitation_current: Final = excitation_current


class TorqueAmpConfigReading(Record):
    """DBC message TorqueAmpConfig without Counter: gain, cut-off [Hz], hub temperature [degC], ADC FS [V].

    Read-only, built at every read: a :class:`model.record.Record`.

    Parameters
    ----------
    amplifier_gain : int
        AmplifierGain: nominal gain G_a.
    filter_cutoff : float
        FilterCutoff: low-pass cut-off [Hz].
    amplifier_temp : float
        AmplifierTemp: hub temperature [degC].
    adc_full_scale : float
        AdcFullScale: ADC full scale [V].
    """

    _fields = ("amplifier_gain", "filter_cutoff", "amplifier_temp", "adc_full_scale")
    __slots__ = _fields

    def __init__(
        self, amplifier_gain: int, filter_cutoff: float, amplifier_temp: float, adc_full_scale: float
    ) -> None:
        self.amplifier_gain: Final = amplifier_gain
        self.filter_cutoff: Final = filter_cutoff
        self.amplifier_temp: Final = amplifier_temp
        self.adc_full_scale: Final = adc_full_scale


def shear_stress_pa(torque_nm: np.ndarray | float, params: TorqueTransducerParams) -> np.ndarray | float:
    """Torsional shear stress at the hub surface, tau = 16 T D / (pi (D^4 - d^4)) [Pa].

    Parameters
    ----------
    torque_nm : numpy.ndarray or float
        Hub torque T [N·m].
    params : TorqueTransducerParams
        The hub section (D, d).

    Returns
    -------
    numpy.ndarray or float
        Shear stress tau [Pa].
    """
    d_out, d_in = params.shaft_outer_diameter_m, params.shaft_inner_diameter_m
    return 16.0 * np.asarray(torque_nm, dtype=float) * d_out / (math.pi * (d_out**4 - d_in**4))


def bridge_sensitivity_per_nm(params: TorqueTransducerParams) -> float:
    """Bare-bridge output per N·m, k eps45 / T = 8 k D / (pi G (D^4 - d^4)) [V/V/(N·m)].

    Parameters
    ----------
    params : TorqueTransducerParams
        The hub section, shear modulus and gauge factor.

    Returns
    -------
    float
        Bridge sensitivity [V/V/(N·m)].
    """
    return float(params.gauge_factor * shear_stress_pa(1.0, params) / (2.0 * params.shear_modulus_pa))


def chain_sensitivity_v_per_nm(params: TorqueTransducerParams) -> float:
    """Amplifier output per N·m at the reference temperature, bridge V/V/(N·m) x Vex x gain [V/(N·m)].

    Parameters
    ----------
    params : TorqueTransducerParams
        The chain's parameters.

    Returns
    -------
    float
        Chain sensitivity [V/(N·m)] (the paper's "20.04 mV/V per N·m", read as mV per N·m).
    """
    return bridge_sensitivity_per_nm(params) * params.excitation_v * params.amplifier_gain


def _half_bridge(r_top: float, r_bottom: float) -> float:
    """Voltage ratio at the midpoint of a half bridge (top arm to +Vex, bottom arm to 0)."""
    return r_bottom / (r_top + r_bottom)


def _parallel(r1: float, r2: float) -> float:
    return r1 * r2 / (r1 + r2)


@lru_cache(maxsize=8)
def _butterworth(
    order: int, cutoff_hz: float, dt_ns: int
) -> tuple[tuple[float, ...], tuple[float, ...], float]:
    """Digital Butterworth (bilinear, prewarped) at step ``dt_ns``: (b, a, sum h^2) padded to biquads.

    sum h^2 is the white-noise power gain of the discrete filter (impulse response energy). All are
    Python floats (the chain's arithmetic then stays off numpy scalars).
    """
    from scipy import signal  # imported when a transducer is built: scipy.signal is slow to import

    fs = 1e9 / dt_ns
    if cutoff_hz >= fs / 2:
        raise ParameterError(
            f"{SECTION}.filter_cutoff_hz = {cutoff_hz!r}: must be below half the physics rate ({fs / 2:g} Hz)"
        )
    b, a = signal.butter(order, cutoff_hz, fs=fs)
    impulse = np.zeros(max(1000, int(50 * fs / cutoff_hz)))
    impulse[0] = 1.0
    power_gain = float(np.sum(signal.lfilter(b, a, impulse) ** 2))
    pad = 3 - len(b)
    return tuple(b.tolist()) + (0.0,) * pad, tuple(a.tolist()) + (0.0,) * pad, power_gain


class _LowPass:
    """Biquad in transposed direct form II, started at the steady state of ``first_input``.

    The step (hence the coefficients) is known from the second physics step on; the first input is
    passed through and held as the initial steady state, taken up when the coefficients are first set.
    """

    __slots__ = ("_a1", "_a2", "_b0", "_b1", "_b2", "_s1", "_s2", "first_input")

    def __init__(self) -> None:
        self.first_input: float | None = None
        self._s1 = self._s2 = 0.0
        self._b0 = self._b1 = self._b2 = self._a1 = self._a2 = math.nan

    def set_coefficients(self, b: tuple[float, ...], a: tuple[float, ...]) -> None:
        if self.first_input is not None:
            x0, self.first_input = self.first_input, None
            self._s2 = (b[2] - a[2]) * x0
            self._s1 = (b[1] - a[1]) * x0 + self._s2
        self._b0, self._b1, self._b2 = b
        _, self._a1, self._a2 = a

    def step(self, x: float) -> float:
        y = self._b0 * x + self._s1
        self._s1 = self._b1 * x - self._a1 * y + self._s2
        self._s2 = self._b2 * x - self._a2 * y
        return y


class TorqueTransducer:
    """The emulated hub torque transducer and its bridge amplifier (DBC TorqueBridge, TorqueAmpConfig).

    Faults (:data:`FAULTS`): ``open_arm`` and ``short_arm`` (one arm open or shorted: the output
    saturates, ExcitationFault from the current, x0.5 or x1.5), ``saturation`` (the amplifier output
    stuck at its positive rail: Overrange). ``shunt_cal(True)`` switches Rs across one arm.

    Parameters
    ----------
    params : TorqueTransducerParams
        The chain's parameters.
    rng : numpy.random.Generator
        Seeded source, spawned into the amplifier noise and the temperature fluctuation.

    Attributes
    ----------
    params : TorqueTransducerParams
        The chain's parameters.
    temperature_c : float
        Hub temperature at the latest step [degC].
    """

    def __init__(self, params: TorqueTransducerParams, rng: np.random.Generator) -> None:
        self.params = params
        self._k_eps_per_nm = bridge_sensitivity_per_nm(params)
        noise_rng, temperature_rng = rng.spawn(2)
        self._noise = NormalStream(noise_rng)
        self._temperature_fluctuation = OrnsteinUhlenbeck(
            params.temperature_fluctuation_k_rms,
            params.temperature_correlation_time_s,
            NormalStream(temperature_rng),
        )
        self._filter = _LowPass()
        # constants of update() [V/V, 1/K]; the filtered noise's scale is set with the step
        self._noise_rms_v_per_v = 1e-6 * params.noise_uv_per_v_rms
        self._gain_drift_per_k = 1e-6 * params.gain_drift_ppm_per_k
        self._dt_ns: int | None = None
        self._filtered_noise_v_per_v = math.nan
        self._faults: set[str] = set()
        self._shunt = False
        self._t0_ns = 0
        self._last_ns: int | None = None
        self._reading: TorqueBridgeReading | None = None
        self.temperature_c = params.ambient_temperature_c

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
        switch_fault(self._faults, fault, active, FAULTS, "torque")

    def shunt_cal(self, active: bool) -> None:
        """Switch the shunt-calibration resistor across one bridge arm (Vout/Vex += R / (2R + 4Rs)).

        Parameters
        ----------
        active : bool
            True to switch Rs in, False to switch it out.
        """
        self._shunt = active

    def update(self, t_ns: int, truth: Truth) -> None:
        """Advance the chain to ``t_ns`` with the plant's hub torque (called at every physics step).

        Parameters
        ----------
        t_ns : int
            Time of the physics step [ns], after the previous one.
        truth : model.plant.truth.Truth
            The plant's state at ``t_ns`` (hub torque).

        Raises
        ------
        model.errors.ParameterError
            If ``t_ns`` is not after the previous step, or the cut-off is not below half the
            physics rate.
        """
        p = self.params
        last_ns = self._last_ns
        if last_ns is None:
            self._t0_ns = t_ns
            fluctuation = self._temperature_fluctuation.value
        elif t_ns <= last_ns:
            raise ParameterError(f"torque update t_ns = {t_ns}: not after the previous step {last_ns}")
        else:
            fluctuation = self._temperature_fluctuation.step((t_ns - last_ns) * 1e-9)
        self._last_ns = t_ns
        self.temperature_c = self._temperature((t_ns - self._t0_ns) * 1e-9, fluctuation)
        ratio, r_bridge = self._bridge(truth.hub_torque_nm)
        delta_t = self.temperature_c - p.reference_temperature_c
        ratio += 1e-6 * (p.zero_offset_uv_per_v + p.zero_drift_uv_per_v_per_k * delta_t)
        gain = p.amplifier_gain * (1.0 + self._gain_drift_per_k * delta_t)
        if last_ns is None:  # the stationary output: signal plus noise of the stated rms
            y = (ratio + self._noise_rms_v_per_v * self._noise.draw()) * p.excitation_v * gain
            self._filter.first_input = y
        else:
            dt_ns = t_ns - last_ns
            if dt_ns != self._dt_ns:
                self._set_step(dt_ns)
            noise = self._filtered_noise_v_per_v * self._noise.draw()
            y = self._filter.step((ratio + noise) * p.excitation_v * gain)
        if "saturation" in self._faults:
            y = p.amplifier_rail_v
        y = min(max(y, -p.amplifier_rail_v), p.amplifier_rail_v)
        raw = round_half_even(y / p.adc_full_scale_v * ADC_HALF_RANGE)
        counts = min(max(raw, -ADC_HALF_RANGE), ADC_HALF_RANGE - 1)
        current_a = p.excitation_v / r_bridge
        current_ratio = current_a * p.gauge_resistance_ohm / p.excitation_v
        self._reading = TorqueBridgeReading(
            bridge_counts=counts,
            overrange=counts != raw,
            shunt_cal_active=self._shunt,
            excitation_fault=not (
                p.excitation_current_min_ratio <= current_ratio <= p.excitation_current_max_ratio
            ),
            excitation_sense=p.excitation_v,
            excitation_current=1e3 * current_a,
        )

    def _set_step(self, dt_ns: int) -> None:
        """The low-pass and the scale of the noise behind it for a physics step of ``dt_ns`` [ns]."""
        p = self.params
        b, a, power_gain = _butterworth(p.filter_order, p.filter_cutoff_hz, dt_ns)
        self._filter.set_coefficients(b, a)
        # noise of the stated rms at the filter's output
        self._filtered_noise_v_per_v = self._noise_rms_v_per_v / math.sqrt(power_gain)
        self._dt_ns = dt_ns

    def read(self, t_ns: int) -> TorqueBridgeReading:
        """The TorqueBridge signals as sampled by the ADC at the latest physics step.

        Parameters
        ----------
        t_ns : int
            Read time [ns].

        Returns
        -------
        TorqueBridgeReading
            The signals in DBC units.

        Raises
        ------
        RuntimeError
            Before the first :meth:`update`.
        """
        if self._reading is None:
            raise RuntimeError("TorqueTransducer.read() before the first update()")
        return self._reading

    def read_config(self, t_ns: int) -> TorqueAmpConfigReading:
        """The TorqueAmpConfig signals (configuration and the hub temperature at the latest step).

        Parameters
        ----------
        t_ns : int
            Read time [ns].

        Returns
        -------
        TorqueAmpConfigReading
            The signals in DBC units.
        """
        p = self.params
        return TorqueAmpConfigReading(
            amplifier_gain=p.amplifier_gain,
            filter_cutoff=p.filter_cutoff_hz,
            amplifier_temp=self.temperature_c,
            adc_full_scale=p.adc_full_scale_v,
        )

    def _temperature(self, elapsed_s: float, fluctuation: float) -> float:
        """Hub temperature: ambient + warm-up rise (1 - exp(-t / tau_w)) + an OU fluctuation [degC]."""
        p = self.params
        warmup = p.warmup_rise_k * -math.expm1(-elapsed_s / p.warmup_time_constant_s)
        return p.ambient_temperature_c + warmup + fluctuation

    def _bridge(self, torque_nm: float) -> tuple[float, float]:
        """Solve the bridge: (Vout/Vex, bridge resistance [Ohm]) for hub torque ``torque_nm``."""
        p = self.params
        r = p.gauge_resistance_ohm
        k_eps = self._k_eps_per_nm * torque_nm
        a_top, a_bottom = r * (1.0 - k_eps), r * (1.0 + k_eps)
        b_top, b_bottom = a_bottom, a_top  # the opposite arms
        if self._shunt:
            a_top = _parallel(a_top, p.shunt_resistance_ohm)
        if "open_arm" in self._faults:
            a_top = _OPEN_OHM
        if "short_arm" in self._faults:
            a_top = 0.0
        ratio = _half_bridge(a_top, a_bottom) - _half_bridge(b_top, b_bottom)
        return ratio, _parallel(a_top + a_bottom, b_top + b_bottom)
