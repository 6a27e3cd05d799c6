"""Wheel pickup: teeth per revolution, amplitude law, comparator hysteresis, faults, speed recovery."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from model.errors import ParameterError
from sensors.pickup import WheelPickup, WheelPickupParams

DEFAULT = WheelPickupParams.from_config()
#: wheel speed of 12 km/h on the 1.2138 m tyre at 15 % slip [rad/s]
OMEGA = 12 / 3.6 / 0.6069 / 0.85


def pickup(params: WheelPickupParams = DEFAULT, seed: int = 9) -> WheelPickup:
    return WheelPickup(params, np.random.default_rng(seed))


def revolutions_run(make_track, sensor: WheelPickup, revolutions: int, omega: float = OMEGA):
    track = make_track(sensor)
    track.run(0.5, omega=omega)  # arm the comparator
    start = track.run(0.001, omega=omega, read_every=1)[-1][1][0].pulse_count
    angle0 = track.angle_rad
    frames = track.run(revolutions * 2 * math.pi / omega, omega=omega, read_every=1)
    return frames[-1][1][0].pulse_count - start, (track.angle_rad - angle0) / (2 * math.pi)


def test_counts_per_revolution_are_the_teeth(make_track) -> None:
    counted, turned = revolutions_run(make_track, pickup(), 10)
    assert abs(counted - DEFAULT.teeth * turned) <= 1


def test_gear_ratio_multiplies_the_teeth_per_wheel_revolution(make_track) -> None:
    params = replace(DEFAULT, teeth=30, gear_ratio=2.5)
    counted, turned = revolutions_run(make_track, pickup(params), 4)
    assert abs(counted - 75 * turned) <= 1


def test_missing_pulse_fault_drops_one_tooth_per_revolution(make_track) -> None:
    sensor = pickup()
    sensor.inject("missing_pulse", True)
    counted, turned = revolutions_run(make_track, sensor, 10)
    assert abs(counted - (DEFAULT.teeth - 1) * turned) <= 1


def test_open_coil_gives_no_signal(make_track) -> None:
    sensor = pickup()
    sensor.inject("open_coil", True)
    frames = make_track(sensor).run(1.0, omega=OMEGA)
    assert all(r[0].pulse_count == 0 and r[0].amplitude == 0.0 and not r[0].armed for _, r in frames)


def test_amplitude_is_proportional_to_frequency_and_falls_with_the_gap(make_track) -> None:
    frequency = DEFAULT.teeth * OMEGA / (2 * math.pi)
    reading = make_track(pickup()).run(0.1, omega=OMEGA)[-1][1][0]
    assert reading.amplitude == pytest.approx(DEFAULT.amplitude_vpp_per_hz * frequency)
    wide = replace(DEFAULT, air_gap_mm=DEFAULT.reference_air_gap_mm + 2 * DEFAULT.air_gap_decay_mm)
    assert make_track(pickup(wide)).run(0.1, omega=OMEGA)[-1][1][0].amplitude == pytest.approx(
        reading.amplitude * math.exp(-2)
    )


def test_amplitude_is_capped_at_the_dbc_maximum(make_track) -> None:
    assert make_track(pickup()).run(0.01, omega=200.0)[-1][1][0].amplitude == 51.0


def test_comparator_hysteresis_sets_the_low_speed_cutoff(make_track) -> None:
    sensor = pickup()
    track = make_track(sensor)
    # omega at which the amplitude equals a threshold: A = k N omega / (2 pi) at the reference gap
    arm_omega = DEFAULT.arm_threshold_vpp * 2 * math.pi / (DEFAULT.amplitude_vpp_per_hz * DEFAULT.teeth)
    disarm_omega = DEFAULT.disarm_threshold_vpp / DEFAULT.arm_threshold_vpp * arm_omega
    below = track.run(3.0, omega=0.95 * arm_omega)
    assert all(r[0].pulse_count == 0 and not r[0].armed for _, r in below)
    armed = track.run(1.0, omega=1.05 * arm_omega)[-1][1][0]
    assert armed.armed and armed.pulse_count > 0
    between = track.run(3.0, omega=1.05 * disarm_omega)
    assert all(r[0].armed for _, r in between)
    assert between[-1][1][0].pulse_count > armed.pulse_count
    disarmed = track.run(3.0, omega=0.95 * disarm_omega)
    assert not disarmed[-1][1][0].armed
    assert disarmed[-1][1][0].pulse_count == disarmed[0][1][0].pulse_count


@pytest.mark.parametrize(("speed_kmh", "rms_bound"), [(2.0, 0.004), (12.0, 0.001)])
def test_wheel_speed_from_count_and_edge_age_is_within_the_budget(
    make_track, window_rates, speed_kmh: float, rms_bound: float
) -> None:
    # docs/instruments.md section 3.3: 100 ms windows, pitch error sqrt(2) sigma_p / edges per window
    omega = speed_kmh / 3.6 / 0.6069 / 0.85
    frames = make_track(pickup()).run(30.0, omega=omega)
    edges = [(t, r[0].pulse_count, r[0].last_edge_age) for t, r in frames]
    omegas = np.array(window_rates(edges, 10)[100:]) * 2 * math.pi / DEFAULT.teeth
    relative = omegas / omega - 1
    assert np.std(relative) < rms_bound
    assert np.max(np.abs(relative)) < 0.01
    assert abs(np.mean(relative)) < 0.1 * rms_bound


def test_same_seed_same_readings(make_track) -> None:
    def run(seed: int) -> list:
        return make_track(pickup(seed=seed)).run(2.0, omega=lambda t: 3.0 * t)

    assert run(4) == run(4)
    assert run(4) != run(5)


def test_usage_errors() -> None:
    with pytest.raises(ParameterError, match="'bent_tooth'"):
        pickup().inject("bent_tooth", True)
    with pytest.raises(ParameterError, match=r"disarm_threshold_vpp = 0\.3"):
        replace(DEFAULT, disarm_threshold_vpp=0.3)
