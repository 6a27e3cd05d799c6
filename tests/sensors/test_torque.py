"""The torque chain: bridge physics, amplifier filter, ADC, noise, drift, shunt cal, faults."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
import pytest

from model.errors import ParameterError
from model.plant.truth import Truth
from sensors.torque import (
    ADC_HALF_RANGE,
    TorqueBridgeReading,
    TorqueTransducer,
    TorqueTransducerParams,
    bridge_sensitivity_per_nm,
    chain_sensitivity_v_per_nm,
    shear_stress_pa,
)


@dataclass(frozen=True, slots=True)
class TorqueCalibration:
    """Datasheet calibration of the chain, from counts to hub torque (the tests' reading of the frames).

    :sensitivity_mv_per_v_per_nm: bridge output per N·m [mV/V/(N·m)]; :zero_mv_per_v: bridge output
    at zero torque and the reference temperature [mV/V]; :amplifier_gain, :excitation_v [V],
    :adc_full_scale_v [V]: the nominal conditioning.
    """

    sensitivity_mv_per_v_per_nm: float
    zero_mv_per_v: float
    amplifier_gain: float
    excitation_v: float
    adc_full_scale_v: float

    def mv_per_v(self, counts: np.ndarray | float) -> np.ndarray | float:
        """Bridge output [mV/V]: 1000 (counts / 2^23 AdcFullScale) / gain / Vex (docs/architecture.md)."""
        volts = np.asarray(counts, dtype=float) / ADC_HALF_RANGE * self.adc_full_scale_v
        return 1e3 * volts / self.amplifier_gain / self.excitation_v

    def torque_nm(self, counts: np.ndarray | float) -> np.ndarray | float:
        """Hub torque [N·m] from ADC counts."""
        return (self.mv_per_v(counts) - self.zero_mv_per_v) / self.sensitivity_mv_per_v_per_nm


def nominal_calibration(params: TorqueTransducerParams) -> TorqueCalibration:
    """The datasheet calibration of ``params`` (the logger's default)."""
    return TorqueCalibration(
        sensitivity_mv_per_v_per_nm=1e3 * bridge_sensitivity_per_nm(params),
        zero_mv_per_v=1e-3 * params.zero_offset_uv_per_v,
        amplifier_gain=float(params.amplifier_gain),
        excitation_v=params.excitation_v,
        adc_full_scale_v=params.adc_full_scale_v,
    )


DEFAULT = TorqueTransducerParams.from_config()
#: no drift: the hub stays at the calibration temperature
STEADY = replace(
    DEFAULT,
    ambient_temperature_c=DEFAULT.reference_temperature_c,
    warmup_rise_k=0.0,
    temperature_fluctuation_k_rms=0.0,
)
QUIET = replace(STEADY, noise_uv_per_v_rms=0.0)


def transducer(params: TorqueTransducerParams = DEFAULT, seed: int = 7) -> TorqueTransducer:
    return TorqueTransducer(params, np.random.default_rng(seed))


def counts(frames: list) -> np.ndarray:
    return np.array([readings[0].bridge_counts for _, readings in frames], dtype=float)


def _hold(instrument: TorqueTransducer, torque: float, steps: int = 50) -> TorqueBridgeReading:
    """Hold ``torque`` for ``steps`` 1 ms steps from t = 0; the last reading."""
    reading = None
    for i in range(steps):
        t_ns = i * 1_000_000
        instrument.update(t_ns, Truth(t_ns, 0, 0, 0, 0, torque, 0, 0, 0, 0, False, False))
        reading = instrument.read(t_ns)
    return reading


def test_bridge_matches_imc_steel_formula() -> None:
    # imc: S[mV/V] = 62.1 M[N·m] / d^3[mm] for a solid steel shaft, full bridge, k = 2, G = 82 GPa
    solid = replace(DEFAULT, shaft_outer_diameter_m=0.040, shaft_inner_diameter_m=0.0, shear_modulus_pa=82e9)
    assert 1e3 * bridge_sensitivity_per_nm(solid) == pytest.approx(62.1 / 40.0**3, rel=2e-3)


def test_bridge_matches_hollow_section_table() -> None:
    # instruments.md 3.2 (G = 80 GPa): tube 60/40 gives 0.37 uV/V per N·m and 59 MPa at 2 kN·m
    assert 1e6 * bridge_sensitivity_per_nm(DEFAULT) == pytest.approx(0.37, abs=0.005)
    assert shear_stress_pa(2000.0, DEFAULT) / 1e6 == pytest.approx(59.0, abs=0.5)


def test_default_chain_keeps_adc_unsaturated_to_2500_nm() -> None:
    full_scale_nm = DEFAULT.adc_full_scale_v / chain_sensitivity_v_per_nm(DEFAULT)
    assert full_scale_nm > 2500.0
    for torque in (2500.0, -2500.0):
        assert not _hold(transducer(), torque).overrange


def test_paper_sensitivity_is_reached_by_the_gain_documented() -> None:
    # docs/instruments.md: gain 5456 on the default hub gives the paper's 20.04 mV per N·m
    paper = replace(DEFAULT, amplifier_gain=5456)
    assert 1e3 * chain_sensitivity_v_per_nm(paper) == pytest.approx(20.04, rel=1e-4)


def test_torque_steps_to_counts_match_the_chain(make_track) -> None:
    track = make_track(transducer(STEADY))
    volts_per_count = STEADY.adc_full_scale_v / ADC_HALF_RANGE
    zero_v = 1e-6 * STEADY.zero_offset_uv_per_v * STEADY.excitation_v * STEADY.amplifier_gain
    noise_counts = (
        1e-6 * STEADY.noise_uv_per_v_rms * STEADY.excitation_v * STEADY.amplifier_gain / volts_per_count
    )
    for torque in (-2500.0, -1000.0, 0.0, 450.0, 2000.0, 2500.0):
        settled = counts(track.run(0.3, torque=torque, read_every=1)[100:])
        expected = (torque * chain_sensitivity_v_per_nm(STEADY) + zero_v) / volts_per_count
        # the mean of 200 correlated samples of the filtered noise is within a fraction of its rms
        assert np.mean(settled) == pytest.approx(expected, abs=0.5 * noise_counts)
        assert np.mean(nominal_calibration(STEADY).torque_nm(settled)) == pytest.approx(
            torque, abs=0.5 * noise_counts * volts_per_count / chain_sensitivity_v_per_nm(STEADY)
        )


@pytest.mark.parametrize("order", [1, 2])
def test_zero_torque_noise_rms_is_the_stated_parameter(make_track, order: int) -> None:
    params = replace(STEADY, filter_order=order)
    frames = make_track(transducer(params)).run(10.0, read_every=1)
    mv_per_v = nominal_calibration(params).mv_per_v(counts(frames))
    # 10 000 samples, correlation a few ms: the sample rms is within a few percent of the truth
    assert 1e3 * np.std(mv_per_v) == pytest.approx(params.noise_uv_per_v_rms, rel=0.06)
    assert 1e3 * np.mean(mv_per_v) == pytest.approx(params.zero_offset_uv_per_v, abs=0.05)


@pytest.mark.parametrize("order", [1, 2])
def test_low_pass_is_minus_3_db_at_the_cutoff(make_track, order: int) -> None:
    params = replace(QUIET, filter_order=order)
    fc, amplitude = params.filter_cutoff_hz, 1000.0
    frames = make_track(transducer(params)).run(
        0.5, torque=lambda t: amplitude * math.sin(2 * math.pi * fc * t), read_every=1
    )
    torque = nominal_calibration(params).torque_nm(counts(frames[200:]))
    gain = (torque.max() - torque.min()) / (2 * amplitude)
    assert gain == pytest.approx(1 / math.sqrt(2), abs=0.01)


def test_shunt_cal_adds_r_over_2r_plus_4rs(make_track) -> None:
    sensor = transducer(QUIET)
    track = make_track(sensor)
    calibration = nominal_calibration(QUIET)
    before = track.run(0.3, read_every=1)
    sensor.shunt_cal(True)
    during = track.run(0.3, read_every=1)
    sensor.shunt_cal(False)
    after = track.run(0.3, read_every=1)
    r, rs = QUIET.gauge_resistance_ohm, QUIET.shunt_resistance_ohm
    step = np.mean(calibration.mv_per_v(counts(during[100:]))) - np.mean(
        calibration.mv_per_v(counts(before[100:]))
    )
    # exact but for the ADC step (1.2e-7 mV/V)
    assert step == pytest.approx(1e3 * r / (2 * r + 4 * rs), abs=2e-7)
    assert all(readings[0].shunt_cal_active for _, readings in during)
    assert not any(readings[0].shunt_cal_active for _, readings in before + after)


def test_excitation_sense_and_current_nominal(make_track) -> None:
    frames = make_track(transducer()).run(0.05, torque=1500.0)
    for _, (reading,) in frames:
        assert reading.excitation_sense == DEFAULT.excitation_v
        assert reading.excitation_current == pytest.approx(
            1e3 * DEFAULT.excitation_v / DEFAULT.gauge_resistance_ohm
        )
        assert not reading.excitation_fault


@pytest.mark.parametrize(
    ("fault", "current_ratio", "counts_limit"),
    [
        ("open_arm", 0.5, -ADC_HALF_RANGE),
        ("short_arm", 1.5, ADC_HALF_RANGE - 1),
    ],
)
def test_bridge_arm_faults_show_in_current_and_saturate(
    make_track, fault, current_ratio, counts_limit
) -> None:
    sensor = transducer()
    track = make_track(sensor)
    track.run(0.05, torque=300.0)
    sensor.inject(fault, True)
    ((_, (reading,)),) = track.run(0.05, torque=300.0, read_every=50)
    nominal_ma = 1e3 * DEFAULT.excitation_v / DEFAULT.gauge_resistance_ohm
    # the strained arms shift the ratio by about k eps45 (1e-4 at 300 N·m)
    assert reading.excitation_current == pytest.approx(current_ratio * nominal_ma, rel=1e-3)
    assert reading.excitation_fault and reading.overrange
    assert reading.bridge_counts == counts_limit
    sensor.inject(fault, False)
    ((_, (reading,)),) = track.run(0.1, torque=300.0, read_every=100)
    assert not reading.excitation_fault and not reading.overrange


def test_saturation_fault_pins_the_output(make_track) -> None:
    sensor = transducer()
    sensor.inject("saturation", True)
    for _, (reading,) in make_track(sensor).run(0.05, torque=-100.0):
        assert reading.overrange and reading.bridge_counts == ADC_HALF_RANGE - 1
        assert not reading.excitation_fault


@pytest.mark.parametrize("torque", [3000.0, -3000.0])
def test_torque_beyond_full_scale_clips_with_overrange(make_track, torque: float) -> None:
    ((_, (reading,)),) = make_track(transducer()).run(0.1, torque=torque, read_every=100)
    assert reading.overrange
    assert reading.bridge_counts == (ADC_HALF_RANGE - 1 if torque > 0 else -ADC_HALF_RANGE)


def test_temperature_drift_of_zero_and_gain(make_track) -> None:
    params = replace(
        QUIET,
        ambient_temperature_c=20.0,
        warmup_rise_k=10.0,
        warmup_time_constant_s=0.2,
        gain_drift_ppm_per_k=1000.0,
    )
    sensor = transducer(params)
    track = make_track(sensor)
    track.run(3.0)  # 15 warm-up time constants: the hub is at 30 degC
    temperature = sensor.read_config(track.t_ns).amplifier_temp
    assert temperature == pytest.approx(30.0, abs=1e-3)
    delta_k = temperature - params.reference_temperature_c
    zero = np.mean(nominal_calibration(params).mv_per_v(counts(track.run(0.1, read_every=1))))
    assert 1e3 * zero == pytest.approx(
        (params.zero_offset_uv_per_v + params.zero_drift_uv_per_v_per_k * delta_k) * (1 + 1e-3 * delta_k),
        rel=1e-4,
    )
    loaded = np.mean(
        nominal_calibration(params).torque_nm(counts(track.run(0.3, torque=1000.0, read_every=1)[100:]))
    )
    zero_nm = (1e3 * zero - params.zero_offset_uv_per_v) * 1e-6 / bridge_sensitivity_per_nm(params)
    assert loaded - zero_nm == pytest.approx(1000.0 * (1 + 1e-3 * delta_k), rel=1e-4)


def test_hub_temperature_fluctuates_slowly_and_reproducibly(make_track) -> None:
    sensor = transducer(seed=3)
    track = make_track(sensor)
    temperatures = []
    for _ in range(50):
        track.run(0.1)
        temperatures.append(sensor.read_config(track.t_ns).amplifier_temp)
    assert np.ptp(temperatures) < 5 * DEFAULT.temperature_fluctuation_k_rms
    assert abs(temperatures[0] - DEFAULT.ambient_temperature_c) < 5 * DEFAULT.temperature_fluctuation_k_rms
    assert np.ptp(temperatures) > 0


def test_read_config_reports_the_configuration(make_track) -> None:
    sensor = transducer()
    make_track(sensor).run(0.01)
    config = sensor.read_config(0)
    assert (config.amplifier_gain, config.filter_cutoff, config.adc_full_scale) == (
        DEFAULT.amplifier_gain,
        DEFAULT.filter_cutoff_hz,
        DEFAULT.adc_full_scale_v,
    )


def test_same_seed_same_readings(make_track) -> None:
    def run(seed: int) -> list:
        return make_track(transducer(seed=seed)).run(0.5, torque=lambda t: 800 * t, read_every=1)

    assert run(11) == run(11)
    assert run(11) != run(12)


def test_usage_errors() -> None:
    sensor = transducer()
    with pytest.raises(ParameterError, match="'loose_wire'"):
        sensor.inject("loose_wire", True)
    with pytest.raises(RuntimeError, match="before the first update"):
        sensor.read(0)
    _hold(sensor, 0.0, steps=2)
    with pytest.raises(ParameterError, match="t_ns = 0"):
        _hold(sensor, 0.0, steps=1)


def test_cutoff_above_physics_nyquist_is_refused() -> None:
    sensor = transducer(replace(DEFAULT, filter_cutoff_hz=600.0))
    with pytest.raises(ParameterError, match=r"filter_cutoff_hz = 600\.0"):
        _hold(sensor, 0.0, steps=2)
