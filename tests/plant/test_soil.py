"""The plant's soil laws and launch: peak pressure, saturating creep, clutch-slip launch (docs/plant.md)."""

from __future__ import annotations

from dataclasses import replace

import pytest
from hypothesis import given
from hypothesis import strategies as st

from model.parameters import tyre, vehicle
from model.plant import FieldRun, soil
from model.plant.config import plant_spec
from model.plant.drivetrain import Drivetrain
from model.scenario import load_scenario
from model.tyre import tyre_pressure

SOIL = plant_spec().soil


def test_peak_pressure_lies_between_the_mean_and_the_tyre_pressure() -> None:
    assert soil.peak_pressure(50e3, 165e3, replace(SOIL, peak_pressure_share=0.0)) == 50e3
    assert soil.peak_pressure(50e3, 165e3, replace(SOIL, peak_pressure_share=1.0)) == 165e3
    a = SOIL.peak_pressure_share
    assert soil.peak_pressure(50e3, 165e3, SOIL) == pytest.approx(50e3 + a * 115e3)


def test_tyre_pressure_is_inflation_plus_carcass() -> None:
    assert tyre_pressure(0.0) == pytest.approx(165e3)  # 140 kPa + 25 kPa (tyre_model.toml)
    assert tyre_pressure(0.15) == pytest.approx(0.85 * 140e3 + 25e3)


def peak_kpa(name: str) -> float:
    return FieldRun(load_scenario(name, distance_m=10.0)).peak_pressure_pa / 1e3


def test_peak_pressure_orders_the_papers_matrix() -> None:
    # lower inflation lowers the peak at either load; the heavier vehicle is worse at the same
    # inflation; 34.5 kN at -15 % presses less than 26 kN at full inflation, 34.5 kN at -5 % more
    for load in ("26kn", "34.5kn"):
        peaks = [peak_kpa(f"{load}-{pct}pct-12kmh") for pct in (0, 5, 10, 15)]
        assert peaks == sorted(peaks, reverse=True)
    for pct in (0, 5, 10, 15):
        assert peak_kpa(f"34.5kn-{pct}pct-12kmh") > peak_kpa(f"26kn-{pct}pct-12kmh")
    assert peak_kpa("34.5kn-15pct-12kmh") < peak_kpa("26kn-0pct-12kmh") < peak_kpa("34.5kn-5pct-12kmh")


def test_rupture_share_follows_the_peak_pressure() -> None:
    def mean_rupture(name: str) -> float:
        r = FieldRun(load_scenario(name, distance_m=50.0)).terrain.rupture
        return sum(r) / len(r)

    assert (
        mean_rupture("26kn-15pct-12kmh") < mean_rupture("26kn-0pct-12kmh") < mean_rupture("34.5kn-0pct-12kmh")
    )
    assert mean_rupture("26kn-15pct-12kmh-drained") < 0.01  # drained peat: a mat twice as cohesive


def test_creep_is_one_at_the_reference_speed_and_saturates_at_rest() -> None:
    v_ref, v_c, n = SOIL.reference_speed_mps, SOIL.creep_saturation_speed_mps, SOIL.creep_exponent
    assert soil.creep_factor(v_ref, SOIL) == pytest.approx(1.0)
    assert soil.creep_factor(0.0, SOIL) == pytest.approx(1.0 + (v_ref / v_c) ** n)
    assert soil.creep_factor(-1.0, SOIL) == soil.creep_factor(1.0, SOIL)


@given(st.floats(0.0, 20.0), st.floats(0.0, 20.0))
def test_creep_falls_with_speed_between_its_bounds(v1: float, v2: float) -> None:
    lo, hi = sorted((v1, v2))
    f_lo, f_hi = soil.creep_factor(lo, SOIL), soil.creep_factor(hi, SOIL)
    assert f_hi <= f_lo <= soil.creep_factor(0.0, SOIL)
    assert f_hi > 0.0


def test_launch_slips_the_clutch_at_peak_torque_without_engine_inertia() -> None:
    train = Drivetrain(plant_spec().drivetrain, vehicle())
    assert train.full_load_torque(0.0) == pytest.approx(train.peak_torque_nm)
    assert train.full_load_torque(0.5 * train.peak_radps) == pytest.approx(train.peak_torque_nm)
    assert train.full_load_torque(train.rated_radps) == pytest.approx(train.rated_torque_nm)
    ratio = train.ratio(1)
    slipping = 0.5 * train.peak_radps / ratio
    engaged = 1.5 * train.peak_radps / ratio
    assert train.inertia(1, slipping) == train.wheel_inertia_kgm2
    assert train.inertia(1, engaged) == pytest.approx(
        train.wheel_inertia_kgm2 + plant_spec().drivetrain.engine_inertia_kgm2 * ratio**2
    )
    # the launch traction in first gear beats the rolling resistance on firm ground by far
    radius = tyre().diameter_m / 2.0
    assert train.wheel_torque(1.0, 1, 0.0) / radius > 0.5 * 34.5e3
