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
    """Resolution, margin and fine-scale variability of the plant's own ground (``[terrain_field]``).

    Parameters
    ----------
    cell_m : float
        Resolution of the precomputed ground [m].
    margin_m : float
        Ground prepared before x = 0 and after the path end [m].
    correlation_length_m : float
        Fine-scale variability: AR(1) correlation length [m].
    fine_cv : float
        Fine-scale variability: coefficient of variation of the strength [-].
    """

    cell_m: float
    margin_m: float
    correlation_length_m: float
    fine_cv: float


@dataclass(frozen=True)
class ObstacleSpec:
    """Stumps and logs: Poisson rate, uniform length and height ranges (``[obstacles]``).

    Parameters
    ----------
    rate_per_m : float
        Poisson rate along the path [1/m].
    length_min_m : float
        Shortest obstacle length along the path [m].
    length_max_m : float
        Longest obstacle length along the path [m].
    height_min_m : float
        Lowest height above the surface [m].
    height_max_m : float
        Greatest height above the surface [m].
    """

    rate_per_m: float
    length_min_m: float
    length_max_m: float
    height_min_m: float
    height_max_m: float


@dataclass(frozen=True)
class SoilSpec:
    """The plant's sinkage, mat-rupture, traction and resistance constants (``[soil]``; see ``soil.py``).

    Parameters
    ----------
    mat_stiffness_factor : float
        Factor of m_m in k_eq = k_p + factor m_m; static sinkage z = p / k_eq [-].
    reference_speed_mps : float
        v_ref of the creep law z = z_static (1 + (v_ref/v_c)^n) / (1 + (v/v_c)^n) [m/s].
    creep_exponent : float
        Exponent n of the loading time in the creep law [-].
    creep_saturation_speed_mps : float
        v_c, the speed whose loading time ends the creep [m/s].
    slip_sinkage : float
        z *= 1 + slip_sinkage |slip| (a spinning wheel digs in) [-].
    sinkage_max_m : float
        Greatest sinkage, belly on the ground [m].
    sinkage_time_s : float
        Sinkage relaxes with 1/tau = 1/sinkage_time + |v| / relax_length [s].
    sinkage_relax_length_m : float
        The relax_length of that relaxation [m].
    dig_time_s : float
        Time constant with which a wheel spinning at rest deepens the rut ahead [s].
    peak_pressure_share : float
        Share in the peak pressure p_peak = p + share (p_i + p_c - p) [-].
    rupture_pressure_kpa : float
        Peak contact pressure q_ref at which the surface mat ruptures [kPa].
    rupture_cohesion_exponent : float
        Exponent of the mat strength q = q_ref (c / c_undrained_mean)^exponent [-].
    rupture_width : float
        Logistic width of the rupture in p / q [-].
    rupture_sinkage_factor : float
        Sinkage multiplier on a ruptured mat [-].
    rupture_traction_factor : float
        Traction multiplier on a ruptured mat (remoulded peat) [-].
    friction_exponent : float
        Exponent of the traction coefficient mu = mu_ref (tan(phi) / mu_ref)^exponent [-].
    friction_reference : float
        mu_ref, the traction coefficient of the intact mat at tan(phi) = mu_ref [-].
    slip_modulus_factor : float
        Factor of the slip constant s_j = factor K_w / L_contact [-].
    tyre_hysteresis : float
        Factor of the carcass rolling resistance rho_t = factor delta / h [-].
    """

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
    """Engine torque curve, gearbox and wheels (``[drivetrain]``; see ``drivetrain.py``).

    Parameters
    ----------
    n_driven_wheels : int
        Driven wheels (all four, P2).
    efficiency : float
        Efficiency of gearbox and final drive [-].
    final_drive : float
        Final drive ratio [-].
    gear_ratios : tuple of float
        Gearbox ratios, first gear first [-].
    reverse_ratio : float
        Reverse gear ratio [-].
    cruise_engine_fraction : float
        Cruise gear: the highest that turns the engine at least this fraction of rated speed [-].
    upshift_engine_fraction : float
        Shift up once the next gear turns the engine at this fraction of rated speed [-].
    downshift_engine_fraction : float
        Shift down below this fraction of rated speed [-].
    planning_slip : float
        The slip the driver allows for in these speeds [-].
    engine_idle_rpm : float
        Idle speed [rpm].
    engine_peak_torque_rpm : float
        Speed of peak torque [rpm].
    engine_torque_backup : float
        Peak torque / torque at rated power [-].
    engine_high_idle_rpm : float
        Governor cut-off [rpm].
    engine_drag_nm : float
        Engine braking at zero throttle [N m].
    engine_inertia_kgm2 : float
        Engine inertia [kg m^2].
    wheel_inertia_kgm2 : float
        Inertia of one wheel with tyre [kg m^2].
    """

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
    """The driver's lag, PI gains and stuck routine (``[driver]``; see ``driver.py``).

    Parameters
    ----------
    reaction_time_s : float
        The driver acts on what the display showed this long ago [s].
    gain_per_kmh : float
        Proportional gain of the PI on the display error [1/(km/h)].
    integral_time_s : float
        Integral time of the PI [s].
    stuck_speed_kmh : float
        Display speed below which, with throttle >= ``stuck_throttle``, the driver suspects being
        stuck [km/h].
    stuck_throttle : float
        Throttle of that check [-].
    stuck_detect_s : float
        How long both must hold before the driver backs off [s].
    back_off_s : float
        Time with the throttle off [s].
    reverse_s : float
        Time in reverse gear at ``reverse_throttle`` [s].
    reverse_throttle : float
        Throttle in reverse [-].
    """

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
    """When the plant calls the vehicle stuck (``[stuck]``).

    Parameters
    ----------
    speed_mps : float
        Stuck below this speed [m/s] ...
    throttle : float
        ... with at least this throttle [-] ...
    time_s : float
        ... for this long [s].
    release_speed_mps : float
        Free again above this speed [m/s].
    """

    speed_mps: float
    throttle: float
    time_s: float
    release_speed_mps: float


@dataclass(frozen=True)
class PlantSpec:
    """All constants of the plant.

    Parameters
    ----------
    terrain_field : TerrainFieldSpec
        The plant's own ground.
    obstacles : ObstacleSpec
        Stumps and logs.
    soil : SoilSpec
        Soil laws.
    drivetrain : DrivetrainSpec
        Engine, gearbox and wheels.
    driver : DriverSpec
        The driver.
    stuck : StuckSpec
        When the vehicle is stuck.
    """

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
    spec_class: type = cls  # model_of caches by class: a plain type to the type checker (Hashable)
    return cls(**dict(validate(model_of(spec_class), table, f"plant.toml [{name}]")))


@cache
def plant_spec() -> PlantSpec:
    """The constants of ``plant.toml``.

    Returns
    -------
    PlantSpec
        Every table, checked (read once, cached).

    Raises
    ------
    ParameterError
        Naming the table, key and value of a bad table.
    """
    raw = read_packaged_toml("model.plant", "plant.toml")
    return PlantSpec(
        terrain_field=_section(TerrainFieldSpec, raw, "terrain_field"),
        obstacles=_section(ObstacleSpec, raw, "obstacles"),
        soil=_section(SoilSpec, raw, "soil"),
        drivetrain=_section(DrivetrainSpec, raw, "drivetrain"),
        driver=_section(DriverSpec, raw, "driver"),
        stuck=_section(StuckSpec, raw, "stuck"),
    )
