"""Constants of the plant, loaded from ``model/plant/plant.toml`` into frozen dataclasses (SI units).

Each table is checked by the validation layer (``model/schema.py``): every key known and present,
strict types, finite numbers; a bad table raises ParameterError naming the table, key and value.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache
from typing import Any, TypeVar

from model.schema import model_of, validate
from model.tomlfile import read_packaged_toml


@dataclass(frozen=True)
class TerrainFieldSpec:
    """Resolution [m], margin [m], AR(1) correlation length [m] and CV [-] of the plant's own ground."""

    cell_m: float
    margin_m: float
    correlation_length_m: float
    fine_cv: float


@dataclass(frozen=True)
class ObstacleSpec:
    """Stumps and logs: Poisson rate [1/m], uniform length and height ranges [m]."""

    rate_per_m: float
    length_min_m: float
    length_max_m: float
    height_min_m: float
    height_max_m: float


@dataclass(frozen=True)
class SoilSpec:
    """The plant's sinkage, mat-rupture, traction and resistance constants (see ``soil.py``)."""

    mat_stiffness_factor: float
    reference_speed_mps: float
    creep_exponent: float
    creep_saturation_speed_mps: float
    slip_sinkage: float
    sinkage_max_m: float
    sinkage_time_s: float
    sinkage_relax_length_m: float
    dig_time_s: float
    peak_pressure_share: float
    rupture_pressure_kpa: float
    rupture_cohesion_exponent: float
    rupture_width: float
    rupture_sinkage_factor: float
    rupture_traction_factor: float
    friction_exponent: float
    friction_reference: float
    slip_modulus_factor: float
    tyre_hysteresis: float


@dataclass(frozen=True)
class DrivetrainSpec:
    """Engine torque curve, gearbox and wheels (see ``drivetrain.py``)."""

    n_driven_wheels: int
    efficiency: float
    final_drive: float
    gear_ratios: tuple[float, ...]
    reverse_ratio: float
    cruise_engine_fraction: float
    upshift_engine_fraction: float
    downshift_engine_fraction: float
    planning_slip: float
    engine_idle_rpm: float
    engine_peak_torque_rpm: float
    engine_torque_backup: float
    engine_high_idle_rpm: float
    engine_drag_nm: float
    engine_inertia_kgm2: float
    wheel_inertia_kgm2: float


@dataclass(frozen=True)
class DriverSpec:
    """The driver's lag, PI gains and stuck routine (see ``driver.py``)."""

    reaction_time_s: float
    gain_per_kmh: float
    integral_time_s: float
    stuck_speed_kmh: float
    stuck_throttle: float
    stuck_detect_s: float
    back_off_s: float
    reverse_s: float
    reverse_throttle: float


@dataclass(frozen=True)
class StuckSpec:
    """When the plant calls the vehicle stuck: speed [m/s], throttle [-], time [s], release speed [m/s]."""

    speed_mps: float
    throttle: float
    time_s: float
    release_speed_mps: float


@dataclass(frozen=True)
class PlantSpec:
    """All constants of the plant."""

    terrain_field: TerrainFieldSpec
    obstacles: ObstacleSpec
    soil: SoilSpec
    drivetrain: DrivetrainSpec
    driver: DriverSpec
    stuck: StuckSpec


T = TypeVar("T")


def _section(cls: type[T], raw: dict[str, Any], name: str) -> T:
    table = raw.get(name)
    if isinstance(table, dict):  # TOML arrays are the dataclasses' tuples
        table = {k: tuple(v) if isinstance(v, list) else v for k, v in table.items()}
    return cls(**dict(validate(model_of(cls), table, f"plant.toml [{name}]")))


@cache
def plant_spec() -> PlantSpec:
    """The constants of ``plant.toml``."""
    raw = read_packaged_toml("model.plant", "plant.toml")
    return PlantSpec(
        terrain_field=_section(TerrainFieldSpec, raw, "terrain_field"),
        obstacles=_section(ObstacleSpec, raw, "obstacles"),
        soil=_section(SoilSpec, raw, "soil"),
        drivetrain=_section(DrivetrainSpec, raw, "drivetrain"),
        driver=_section(DriverSpec, raw, "driver"),
        stuck=_section(StuckSpec, raw, "stuck"),
    )
