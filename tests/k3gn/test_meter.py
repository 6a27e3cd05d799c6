"""The F/V conditioner and the meter's transfer function: scaling, refresh, comparators, holds."""

from __future__ import annotations

import itertools
import math

import pytest

from model.errors import ParameterError
from sensors.k3gn import FrequencyConditioner, K3GNMeter

MA = 1e-3


# --- conditioner -----------------------------------------------------------------------------------
def test_conditioner_static_line_and_saturation(config):
    cond = FrequencyConditioner(config.conditioner)
    full = config.conditioner.full_scale_hz
    assert cond.static_output(0.0) == pytest.approx(4 * MA)
    assert cond.static_output(full / 2) == pytest.approx(12 * MA)
    assert cond.static_output(full) == pytest.approx(20 * MA)
    assert cond.static_output(10 * full) == pytest.approx(4 * MA + 1.05 * 16 * MA)


def test_conditioner_full_scale_is_30_kmh_of_a_130_pulse_per_metre_radar(config):
    cond = FrequencyConditioner(config.conditioner)
    assert cond.static_output(30 / 3.6 * 130) == pytest.approx(20 * MA, rel=1e-6)


def test_conditioner_step_reaches_63_percent_after_one_time_constant(config, h):
    cond = FrequencyConditioner(config.conditioner)
    tau_ns = round(config.conditioner.time_constant_s * 1e9)
    full = config.conditioner.full_scale_hz
    cond.update(0, 0.0)
    for t in range(0, tau_ns + 1, h.STEP_NS):
        cond.update(t, full)
    assert cond.output == pytest.approx(4 * MA + 16 * MA * (1 - math.exp(-1)), rel=1e-9)


def test_conditioner_without_lag_follows_at_once(h):
    cfg = h.custom_config(conditioner={"time_constant_s": 0.0}).conditioner
    cond = FrequencyConditioner(cfg)
    cond.update(0, 0.0)
    cond.update(1, cfg.full_scale_hz)
    assert cond.output == pytest.approx(20 * MA)


def test_conditioner_rejects_negative_frequency(config):
    with pytest.raises(ParameterError, match=r"frequency_hz = -1\.0"):
        FrequencyConditioner(config.conditioner).update(0, -1.0)


# --- scaling, decimal point, display range -------------------------------------------------------
@pytest.mark.parametrize(("input_ma", "pv"), [(4.0, 0), (12.0, 150), (20.0, 300), (10.0, 113), (6.0, 38)])
def test_two_point_scaling_and_decimal_point(config, input_ma, pv, h):
    # 4-20 mA -> 0.0-30.0 km/h: D = (x - 4 mA) * 30 / 16 mA; PV = round(10 D) (10 mA: 11.25 -> 113)
    meter = K3GNMeter(config)
    h.drive(meter, input_ma * MA)
    assert meter.present_value == pv
    assert meter.display == pytest.approx(pv / 10)
    assert meter.decimal_point == 1


@pytest.mark.parametrize(("kmh", "pv"), [(-0.126, -13), (-0.124, -12), (0.126, 13)])
def test_negative_display_rounds_to_nearest(h, kmh, pv):
    cfg = h.custom_config(scaling={"display_1": -10.0, "display_2": 10.0, "decimal_point": 2})
    meter = K3GNMeter(cfg)
    h.drive(meter, h.input_for(cfg, kmh))
    assert meter.present_value == pv


def test_outside_display_range_clamps_and_sets_bit_1(h):
    cfg = h.custom_config(scaling={"display_2": 3000.0, "decimal_point": 3})  # 20 mA -> 3000.000
    meter = K3GNMeter(cfg)
    h.drive(meter, 20 * MA)
    assert meter.present_value == 99999
    assert meter.status_bits & 0b10


def test_input_error_beyond_the_margin_sets_bit_2_and_holds_the_display(config, h):
    meter = K3GNMeter(config)
    t = h.drive(meter, h.input_for(config, 12.3))
    h.drive(meter, 2.0 * MA, start_ns=t)  # below 4 mA - 10 % of 16 mA = 2.4 mA
    assert meter.status_bits & 0b100
    assert meter.present_value == 123


def test_no_measurement_before_the_first_refresh(config, h):
    meter = K3GNMeter(config)
    meter.update(0, 12 * MA)
    assert meter.status_bits & 0b1
    assert math.isnan(meter.display) and meter.present_value == 0
    assert meter.comparators == (False, False, False)


# --- sampling and refresh ------------------------------------------------------------------------
def test_display_changes_only_every_period_times_samples(config, h):
    meter = K3GNMeter(config)
    refresh_ns = config.sampling.refresh_ns  # 50 ms x 2 = 100 ms
    changes, last = [], meter.present_value
    for k in range(0, 600):
        t = k * h.STEP_NS
        meter.update(t, h.input_for(config, k / 20))  # a ramp: every refresh shows a new value
        if meter.present_value != last:
            changes.append(t)
            last = meter.present_value
    intervals = {b - a for a, b in itertools.pairwise(changes)}
    assert intervals == {refresh_ns}


def test_display_is_the_mean_of_the_averaged_samples(config, h):
    meter = K3GNMeter(config)
    period = config.sampling.period_ns
    meter.update(0, h.input_for(config, 10.0))  # sample 1 at t = 0
    meter.update(period, h.input_for(config, 20.0))  # sample 2 at t = period: refresh
    assert meter.present_value == 150


def test_time_going_back_is_refused(config):
    meter = K3GNMeter(config)
    meter.update(10 * config.sampling.period_ns, 12 * MA)
    with pytest.raises(ParameterError, match="t_ns = 0"):
        meter.update(0, 12 * MA)


# --- comparators with hysteresis -----------------------------------------------------------------
def test_comparators_follow_the_band_with_hysteresis(config, h):
    # band 10.0 .. 15.0 km/h, hysteresis 0.2 km/h (PV units: 100 .. 150, 2)
    meter = K3GNMeter(config)
    t = 0
    seen = []
    for kmh in (12.0, 15.1, 14.9, 14.8, 12.0, 9.9, 10.1, 10.2, 15.0):
        t = h.drive(meter, h.input_for(config, kmh), start_ns=t, duration_ns=200_000_000)
        seen.append(tuple(meter.comparators))
    assert seen == [
        (False, True, False),  # 12.0 in the band
        (True, False, False),  # 15.1 > 15.0: H on
        (True, False, False),  # 14.9 > 15.0 - 0.2: H stays on
        (False, True, False),  # 14.8 <= 14.8: H off
        (False, True, False),
        (False, False, True),  # 9.9 < 10.0: L on
        (False, False, True),  # 10.1 < 10.0 + 0.2: L stays
        (False, True, False),  # 10.2 >= 10.2: L off
        (False, True, False),  # 15.0 is not above 15.0
    ]


def test_outputs_appear_in_the_status_word(meter, config):
    bits = config.status_bits
    assert meter.status_bits == 1 << bits.output_pass


# --- max / min hold ------------------------------------------------------------------------------
def test_peak_and_valley_hold_and_reset(config, h):
    meter = K3GNMeter(config)
    t = 0
    for kmh in (12.0, 18.5, 7.25, 11.0):
        t = h.drive(meter, h.input_for(config, kmh), start_ns=t)
    assert (meter.maximum, meter.minimum) == pytest.approx((18.5, 7.3))
    meter.reset_hold()
    assert (meter.maximum, meter.minimum) == pytest.approx((11.0, 11.0))


def test_decimal_point_write_rescales_and_restarts_holds(meter):
    meter.write_variable("decimal_point", 2)
    assert meter.present_value == 1230 and meter.display == pytest.approx(12.3)
    assert meter.maximum == pytest.approx(12.3)
    with pytest.raises(ParameterError, match="decimal_point = 5"):
        meter.write_variable("decimal_point", 5)


# --- faults --------------------------------------------------------------------------------------
def test_input_open_fault_gives_an_input_error_on_4_20_ma(config, h):
    meter = K3GNMeter(config)
    meter.inject("input_open", True)
    h.drive(meter, 12 * MA)
    assert meter.status_bits & 0b100


def test_offline_fault_and_unknown_fault(meter):
    meter.inject("offline", True)
    assert not meter.online
    meter.inject("offline", False)
    assert meter.online
    with pytest.raises(ParameterError, match="'melted'"):
        meter.inject("melted", True)


def test_software_restart_clears_the_measurement(meter, h):
    meter.restart()
    assert meter.status_bits & 0b1 and math.isnan(meter.maximum)
