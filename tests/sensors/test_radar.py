"""Doppler radar: pulses per metre, scale error, noise, lock speed, dropouts, wrap, speed recovery."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from model.errors import ParameterError
from sensors.radar import DopplerRadar, RadarParams

DEFAULT = RadarParams.from_config()
NO_DROPOUTS = replace(DEFAULT, dropout_rate_per_s=0.0)
IDEAL = replace(NO_DROPOUTS, speed_noise_rms=0.0, edge_jitter_s=0.0)
KMH = 1 / 3.6


def radar(params: RadarParams = DEFAULT, seed: int = 5) -> DopplerRadar:
    return DopplerRadar(params, np.random.default_rng(seed))


def unwrapped_counts(frames: list) -> np.ndarray:
    counts = np.array([readings[0].pulse_count for _, readings in frames])
    return np.concatenate([[counts[0]], counts[0] + np.cumsum(np.diff(counts) % 65536)])


def test_scale_is_the_mounting_angle_cosine_ratio() -> None:
    params = replace(DEFAULT, mount_angle_deg=35.0, mount_angle_error_deg=0.5, calibration_error=0.01)
    assert params.scale == pytest.approx(1.01 * math.cos(math.radians(35.5)) / math.cos(math.radians(35.0)))
    assert replace(params, mount_angle_error_deg=0.0, calibration_error=0.0).scale == 1.0


@pytest.mark.parametrize("speed_kmh", [3.0, 12.0, 25.0])
def test_counts_over_a_distance_are_distance_times_pulses_per_metre(make_track, speed_kmh: float) -> None:
    track = make_track(radar(IDEAL))
    frames = track.run(20.0, speed=speed_kmh * KMH)
    expected = track.position_m * IDEAL.pulses_per_m * IDEAL.scale
    assert abs(unwrapped_counts(frames)[-1] - expected) <= 1


def test_speed_noise_averages_out_over_distance(make_track) -> None:
    track = make_track(radar(NO_DROPOUTS))
    frames = track.run(30.0, speed=12 * KMH)
    expected = track.position_m * DEFAULT.pulses_per_m * DEFAULT.scale
    # OU noise integrated over T: relative sd sigma sqrt(2 tau / T) = 3.7e-4 here; 5 sd
    bound = 5 * DEFAULT.speed_noise_rms * math.sqrt(2 * DEFAULT.speed_noise_correlation_time_s / 30.0)
    assert unwrapped_counts(frames)[-1] == pytest.approx(expected, rel=bound)


def test_output_frequency_follows_speed_with_the_noise_parameter(make_track) -> None:
    sensor = radar(NO_DROPOUTS)
    track = make_track(sensor)
    frequencies = []
    for _ in range(2000):
        track.run(0.01, speed=10 * KMH)
        frequencies.append(sensor.frequency_hz)
    relative = np.array(frequencies) / (10 * KMH * DEFAULT.pulses_per_m * DEFAULT.scale) - 1
    assert np.std(relative) == pytest.approx(DEFAULT.speed_noise_rms, rel=0.1)
    assert abs(np.mean(relative)) < 0.1 * DEFAULT.speed_noise_rms


def test_no_output_below_the_lock_speed(make_track) -> None:
    sensor = radar(NO_DROPOUTS)
    track = make_track(sensor)
    slow = track.run(2.0, speed=0.9 * DEFAULT.lock_speed_kmh * KMH)
    assert all(r[0].pulse_count == 0 and not r[0].signal_valid and r[0].quality == 0 for _, r in slow)
    assert sensor.frequency_hz == 0.0
    fast = track.run(2.0, speed=1.2 * DEFAULT.lock_speed_kmh * KMH)
    assert fast[-1][1][0].signal_valid and fast[-1][1][0].pulse_count > 0
    assert sensor.frequency_hz > 0.0


def test_quality_ramps_from_lock_to_full_quality_speed(make_track) -> None:
    sensor = radar(NO_DROPOUTS)
    track = make_track(sensor)
    at_lock = track.run(0.1, speed=DEFAULT.lock_speed_kmh * KMH)[-1][1][0]
    at_full = track.run(0.1, speed=DEFAULT.full_quality_speed_kmh * KMH)[-1][1][0]
    middle_kmh = (DEFAULT.lock_speed_kmh + DEFAULT.full_quality_speed_kmh) / 2
    middle = track.run(0.1, speed=middle_kmh * KMH)[-1][1][0]
    assert at_lock.quality == round(DEFAULT.quality_at_lock_pct)
    assert at_full.quality == 100
    assert middle.quality == round((DEFAULT.quality_at_lock_pct + 100) / 2)


def test_injected_dropout_stops_the_count(make_track) -> None:
    sensor = radar(NO_DROPOUTS)
    track = make_track(sensor)
    before = track.run(1.0, speed=12 * KMH)[-1][1][0]
    sensor.inject("dropout", True)
    during = track.run(1.0, speed=12 * KMH)
    assert all(r[0].pulse_count == before.pulse_count and not r[0].signal_valid for _, r in during)
    assert during[-1][1][0].quality == 0 and sensor.frequency_hz == 0.0
    assert during[-1][1][0].last_edge_age == pytest.approx(0.65535)
    sensor.inject("dropout", False)
    after = track.run(0.5, speed=12 * KMH)[-1][1][0]
    assert after.signal_valid and after.pulse_count > before.pulse_count


def test_random_dropouts_cover_the_expected_share_of_time(make_track) -> None:
    params = replace(DEFAULT, dropout_rate_per_s=1.0, dropout_mean_duration_s=0.2)
    frames = make_track(radar(params)).run(60.0, speed=12 * KMH)
    invalid = np.mean([not r[0].signal_valid for _, r in frames])
    # alternating exponential gaps (mean 1 s) and dropouts (mean 0.2 s): share 0.2 / 1.2;
    # about 50 dropouts in 60 s, so the share's relative sd is about 0.2
    assert invalid == pytest.approx(0.2 / 1.2, rel=0.5)
    assert invalid > 0


def test_pulse_count_wraps_at_65536(make_track) -> None:
    frames = make_track(radar(IDEAL)).run(16.0, speed=40.0)
    counts = np.array([r[0].pulse_count for _, r in frames])
    assert counts.max() < 65536
    assert np.any(np.diff(counts) < 0)
    assert unwrapped_counts(frames)[-1] == pytest.approx(
        16.0 * 40.0 * IDEAL.pulses_per_m * IDEAL.scale, abs=60
    )


def test_rate_and_age_at_constant_speed_and_after_a_stop(make_track) -> None:
    track = make_track(radar(IDEAL))
    moving = track.run(1.0, speed=5.0)[-1][1][0]
    frequency = 5.0 * IDEAL.pulses_per_m * IDEAL.scale
    assert moving.pulse_rate == pytest.approx(frequency, rel=1e-3)
    assert moving.last_edge_age <= 1 / frequency + 1e-3
    stopped = track.run(1.0, speed=0.0)[-1][1][0]
    assert stopped.pulse_rate == 0.0 and stopped.last_edge_age == pytest.approx(0.65535)
    assert not stopped.signal_valid


@pytest.mark.parametrize("speed_kmh", [2.0, 12.0, 20.0])
def test_speed_from_count_and_edge_age_is_within_the_budget(
    make_track, window_rates, speed_kmh: float
) -> None:
    # docs/instruments.md section 2.3: 100 ms windows, 0.56 % rms, |error| < 2 % at the default noise
    frames = make_track(radar(NO_DROPOUTS)).run(30.0, speed=speed_kmh * KMH)
    edges = [(t, r[0].pulse_count, r[0].last_edge_age) for t, r in frames]
    speeds = np.array(window_rates(edges, 10)[100:]) / DEFAULT.pulses_per_m
    relative = speeds / (speed_kmh * KMH * DEFAULT.scale) - 1
    assert np.std(relative) < 0.0065
    assert np.max(np.abs(relative)) < 0.02
    assert abs(np.mean(relative)) < 0.001


def test_speed_from_count_timing_budget_without_speed_noise(make_track, window_rates) -> None:
    params = replace(NO_DROPOUTS, speed_noise_rms=0.0)
    frames = make_track(radar(params)).run(10.0, speed=12 * KMH)
    edges = [(t, r[0].pulse_count, r[0].last_edge_age) for t, r in frames]
    relative = np.array(window_rates(edges, 10)[100:]) / (params.pulses_per_m * 12 * KMH * params.scale) - 1
    # jitter 20 us on both edges and the 10 us age step over about 100 ms: < 0.15 %
    assert np.max(np.abs(relative)) < 0.0015


def test_same_seed_same_readings(make_track) -> None:
    def run(seed: int) -> list:
        return make_track(radar(seed=seed)).run(3.0, speed=lambda t: 2.0 * t)

    assert run(1) == run(1)
    assert run(1) != run(2)


def test_usage_errors(make_track) -> None:
    sensor = radar()
    with pytest.raises(ParameterError, match="'mud'"):
        sensor.inject("mud", True)
    track = make_track(sensor)
    track.run(0.002)
    track.t_ns -= 2 * track.step_ns
    with pytest.raises(ParameterError, match="not after the previous step"):
        track.run(0.001)


def test_parameter_cross_checks() -> None:
    with pytest.raises(ParameterError, match=r"mount_angle_error_deg = 20\.0"):
        replace(DEFAULT, mount_angle_deg=80.0, mount_angle_error_deg=20.0)
    with pytest.raises(ParameterError, match=r"full_quality_speed_kmh = 0\.4"):
        replace(DEFAULT, full_quality_speed_kmh=0.4)
