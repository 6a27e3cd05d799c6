"""The plant: determinism, integer-ns time, balances, stuck handling, obstacles, the driver."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from model.parameters import G_N_PER_KG
from model.plant import Driver, FieldRun, Truth
from model.plant.config import plant_spec
from model.plant.drivetrain import REVERSE
from model.plant.terrain_field import draw_obstacles
from model.scenario import load_scenario

DISPLAY_PERIOD_NS = 100_000_000


def drive(run: FieldRun, max_steps: int | None = None) -> list[Truth]:
    """Drive ``run`` with an ideal 100 ms display of the true speed; return the truth of every step."""
    out: list[Truth] = []
    display = None
    while not run.done and (max_steps is None or len(out) < max_steps):
        if run.t_ns % DISPLAY_PERIOD_NS == 0:
            display = run.speed_mps * 3.6
        out.append(run.step(run.driver.command(run.t_ns, display)))
    return out


def test_same_scenario_and_seed_give_the_same_truth() -> None:
    sc = load_scenario("26kn-0pct-12kmh", distance_m=30.0)
    a, b = drive(FieldRun(sc), 20_000), drive(FieldRun(sc), 20_000)
    # every field of every step, bit for bit: repr round-trips floats and tells NaN from NaN alike
    assert [repr(t) for t in a] == [repr(t) for t in b]
    c = drive(FieldRun(replace(sc, seed=sc.seed + 1)), 20_000)
    assert [t.position_m for t in a] != [t.position_m for t in c]


def test_time_is_integer_nanoseconds_at_the_physics_rate() -> None:
    sc = load_scenario("26kn-15pct-12kmh", distance_m=5.0)
    sc = replace(sc, physics_rate_hz=2000)
    run = FieldRun(sc)
    assert run.dt_ns == 500_000
    truths = drive(run, 3000)
    assert all(type(t.t_ns) is int for t in truths)
    assert [t.t_ns for t in truths] == [500_000 * (k + 1) for k in range(len(truths))]


def test_a_run_reaches_the_end_of_the_path() -> None:
    run = FieldRun(load_scenario("26kn-15pct-12kmh"))
    truths = drive(run)
    assert run.done and truths[-1].position_m >= 200.0
    assert truths[-1].t_ns < run.scenario.max_duration_ns
    assert not any(t.stuck for t in truths)
    mobile = [t for t in truths if t.speed_true_mps > 2.5]
    assert 0.0 < np.mean([t.slip for t in mobile]) < 0.4
    assert max(t.speed_true_mps for t in truths) < 1.3 * run.scenario.target_speed_mps


def test_impulse_and_wheel_torque_balance() -> None:
    run = FieldRun(load_scenario("26kn-5pct-12kmh", distance_m=60.0))
    truths = drive(run, 40_000)
    dt = run.dt_ns / 1e9
    mass = run.scenario.load_n / G_N_PER_KG
    impulse = sum((t.tractive_force_n - t.motion_resistance_n) * dt for t in truths)
    assert impulse == pytest.approx(mass * truths[-1].speed_true_mps, rel=1e-9, abs=1e-6)
    # n hub torques = r F + J_wheels alpha: the difference integrates to J_wheels * delta omega
    n, radius = plant_spec().drivetrain.n_driven_wheels, float(run.contact.rolling_radius_m)
    spin = sum((n * t.hub_torque_nm - radius * t.tractive_force_n) * dt for t in truths)
    assert spin == pytest.approx(run.drivetrain.wheel_inertia_kgm2 * truths[-1].wheel_omega_radps, rel=1e-9)
    # the angle is the integral of omega
    assert truths[-1].wheel_angle_rad == pytest.approx(sum(t.wheel_omega_radps for t in truths) * dt)


def test_cruise_traction_balances_resistance() -> None:
    run = FieldRun(load_scenario("26kn-15pct-12kmh"))
    cruise = [t for t in drive(run) if t.speed_true_mps > 3.0]
    force = np.mean([t.tractive_force_n for t in cruise])
    assert force == pytest.approx(np.mean([t.motion_resistance_n for t in cruise]), rel=0.05)
    power = np.mean([t.hub_torque_nm * t.wheel_omega_radps for t in cruise]) * 4
    assert 0.5 * 40e3 < power / 0.9 < 40e3  # engine power used: Table 2's 40 kW, drivetrain efficiency 0.9


def test_stuck_wheels_spin_the_vehicle_stops_and_the_driver_recovers() -> None:
    run = FieldRun(load_scenario("26kn-0pct-12kmh"))
    truths = drive(run)
    stuck = [t for t in truths if t.stuck]
    assert stuck, "26 kN at full inflation sticks (P2 Fig 12)"
    episodes: list[list[Truth]] = []
    for prev, t in zip([None, *truths], truths, strict=False):
        if t.stuck:
            if prev is None or not prev.stuck:
                episodes.append([])
            episodes[-1].append(t)
    for ep in episodes:  # no progress while stuck (it may back out of the rut and run up again)
        assert max(t.position_m for t in ep) <= ep[0].position_m + 0.01
    spinning = [t for t in stuck if t.speed_true_mps == 0.0 and t.wheel_omega_radps > 1.0]
    assert spinning and all(t.slip == 1.0 for t in spinning)
    kinds = [kind for _, kind, _ in run.events]
    assert kinds.count("stuck") == kinds.count("unstuck") >= 1
    assert "back_off" in kinds and "reversing" in kinds
    assert truths[-1].position_m >= 200.0  # recovered and finished


def test_a_hopeless_run_ends_at_the_safety_limit() -> None:
    sc = replace(load_scenario("34.5kn-0pct-12kmh"), max_duration_s=20.0)
    run = FieldRun(sc)
    truths = drive(run)
    assert run.done and truths[-1].t_ns == sc.max_duration_ns
    assert truths[-1].position_m < sc.distance_m
    assert truths[-1].stuck and run.stuck_time_ns > 0.5 * sc.max_duration_ns


def test_obstacles_follow_the_documented_poisson_rate() -> None:
    spec = plant_spec()
    o = spec.obstacles
    length = 20_000.0
    obstacles = draw_obstacles(length, 1.2138, spec, seed=5)
    expected = o.rate_per_m * length
    assert abs(len(obstacles) - expected) < 4 * math.sqrt(expected)
    assert all(o.height_min_m <= ob.height_m <= o.height_max_m for ob in obstacles)
    assert all(o.length_min_m <= ob.end_m - ob.start_m <= o.length_max_m for ob in obstacles)
    assert {ob.kind for ob in obstacles} == {"stump", "log"}
    gaps = np.diff([ob.start_m for ob in obstacles])
    assert np.mean(gaps) == pytest.approx(1 / o.rate_per_m, rel=0.1)  # exponential gaps


def test_obstacles_show_in_truth_and_events() -> None:
    run = FieldRun(load_scenario("26kn-15pct-12kmh"))
    truths = drive(run)
    first = run.terrain.obstacles[0]
    on = [t for t in truths if t.obstacle]
    assert on and all(first.start_m - 0.1 <= t.position_m for t in on[:1])
    obstacle_events = [d for _, kind, d in run.events if kind == "obstacle"]
    assert len(obstacle_events) == len(run.terrain.obstacles)
    assert f"at {first.start_m:.1f} m" in obstacle_events[0]


def test_driver_reacts_after_his_delay_and_holds_on_missing_reading() -> None:
    spec = plant_spec().driver
    driver = Driver(
        spec, target_kmh=12.0, cruise_gear=4, upshift_kmh=(5, 7, 9, 11, 13), downshift_kmh=(0, 3, 5, 7, 9, 11)
    )
    step = 1_000_000
    delay = round(spec.reaction_time_s * 1e9)
    throttles = [driver.command(k * step, 0.0) for k in range(delay // step + 5)]
    assert throttles[delay // step - 1] == 0.0 and throttles[-1] == 1.0  # nothing before the delay
    t0 = len(throttles) * step
    for k in range(3000):  # display jumps to 14 km/h: he lets off only after the delay
        th = driver.command(t0 + k * step, 14.0)
        if k * step < delay:
            assert th == 1.0
    assert th < 1.0
    held = driver.throttle
    assert all(driver.command(t0 + (3000 + k) * step, None) == held for k in range(2000))


def test_driver_perceives_what_the_display_showed_his_delay_ago() -> None:
    spec = plant_spec().driver
    driver = Driver(spec, 12.0, 3, (5.0, 7.0, 9.0, 11.0, 13.0), (0.0, 3.0, 5.0, 7.0, 9.0, 11.0))
    step, delay = 1_000_000, round(spec.reaction_time_s * 1e9)
    rng = np.random.default_rng(3)
    # held for 1 to 20 steps at a time, with missing readings and a signed zero among the values
    shown: list[float | None] = []
    while len(shown) < 5_000:
        value = rng.choice([None, -0.0, 0.0, float(rng.uniform(0.0, 14.0))])
        shown += [value] * int(rng.integers(1, 21))
    for k, value in enumerate(shown):
        seen = driver._perceived(k * step, value)
        back = k - delay // step
        expected = shown[back] if back >= 0 else None
        assert seen == expected and (seen is None) == (expected is None), k


def test_driver_shifts_up_to_cruise_gear_and_reverses_when_stuck() -> None:
    spec = plant_spec().driver
    driver = Driver(spec, 12.0, 3, (5.0, 7.0, 9.0, 11.0, 13.0), (0.0, 3.0, 5.0, 7.0, 9.0, 11.0))
    t = 0
    for kmh in np.linspace(0.0, 12.0, 5000):
        driver.command(t, float(kmh))
        t += 1_000_000
    assert driver.gear == 3  # capped at the cruise gear
    while driver.state != "reversing":  # now the display stays at zero with the throttle down
        driver.command(t, 0.0)
        t += 1_000_000
    assert driver.gear == REVERSE and driver.throttle == spec.reverse_throttle


def test_drained_peat_sinks_less() -> None:
    wet = drive(FieldRun(load_scenario("26kn-15pct-12kmh", distance_m=60.0)))
    dry = drive(FieldRun(load_scenario("26kn-15pct-12kmh-drained", distance_m=60.0)))
    assert np.mean([t.sinkage_m for t in dry]) < 0.8 * np.mean([t.sinkage_m for t in wet])


def test_plant_does_not_use_the_papers_model() -> None:
    plant_dir = Path(__file__).resolve().parents[2] / "model" / "plant"
    for path in plant_dir.glob("*.py"):
        text = path.read_text(encoding="utf-8")
        assert "model.predict" not in text and "from model import predict" not in text, path.name
