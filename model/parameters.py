"""Parameter sets of the papers, loaded from ``model/data/parameters.toml`` and converted to SI.

Table 1 (peat terrain, P2/P1), Table 2 (the LGP-30), the 16.9-24 tyre and the mobility limits.
Unit conversions (model-notes "Units"): kN -> N, kPa -> Pa, kN/m^3 -> N/m^3, cm -> m, degrees -> rad,
bulk density g/cm^3 -> unit weight N/m^3 (x 9806.65).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import numpy as np

from model.errors import ParameterError
from model.tomlfile import read_packaged_toml

G_N_PER_KG = 9.80665
TERRAIN_CONDITIONS = ("undrained", "drained")


def json_value(value: np.ndarray | float) -> float | list[float]:
    """A scalar or an array as a JSON value.

    Parameters
    ----------
    value : numpy.ndarray or float
        The value to convert.

    Returns
    -------
    float or list
        A float, or a (nested) list of floats.
    """
    arr = np.asarray(value, dtype=float)
    return float(arr) if arr.ndim == 0 else arr.tolist()


@dataclass(frozen=True)
class TerrainProperties:
    """Peat properties at one or more points (scalars or equal-shape arrays), SI units.

    Parameters
    ----------
    k_p : numpy.ndarray or float
        Underlying peat stiffness k_p [N/m^3].
    m_m : numpy.ndarray or float
        Surface mat stiffness m_m [N/m^3].
    c : numpy.ndarray or float
        Cohesion c [Pa].
    phi : numpy.ndarray or float
        Internal friction angle phi [rad].
    K_w : numpy.ndarray or float
        Shear deformation modulus K_w [m].
    gamma : numpy.ndarray or float
        Bulk unit weight gamma [N/m^3].
    """

    k_p: np.ndarray | float
    m_m: np.ndarray | float
    c: np.ndarray | float
    phi: np.ndarray | float
    K_w: np.ndarray | float
    gamma: np.ndarray | float

    def as_dict(self) -> dict[str, float | list[float]]:
        """The properties with unit-suffixed names (for JSON output).

        Returns
        -------
        dict
            ``k_p_n_m3``, ``m_m_n_m3``, ``c_pa``, ``phi_rad``, ``K_w_m`` and ``gamma_n_m3``, each a float
            or a list of floats.
        """

        return {
            "k_p_n_m3": json_value(self.k_p),
            "m_m_n_m3": json_value(self.m_m),
            "c_pa": json_value(self.c),
            "phi_rad": json_value(self.phi),
            "K_w_m": json_value(self.K_w),
            "gamma_n_m3": json_value(self.gamma),
        }


@dataclass(frozen=True)
class TerrainStatistics:
    """Table 1 for one terrain condition: means and standard deviations in SI units.

    Parameters
    ----------
    condition : str
        Terrain condition, 'undrained' or 'drained'.
    moisture : float
        Moisture content (fraction).
    mean : TerrainProperties
        Means of the properties.
    sd : TerrainProperties
        Standard deviations of the properties.
    """

    condition: str
    moisture: float
    mean: TerrainProperties
    sd: TerrainProperties


@dataclass(frozen=True)
class Vehicle:
    """Table 2: the Seladang LGP-30 (SI units).

    Parameters
    ----------
    mass_kg : float
        Vehicle mass [kg].
    payload_kg : float
        Payload [kg].
    ground_clearance_m : float
        Ground clearance [m].
    wheel_base_m : float
        Wheel base [m].
    wheel_diameter_m : float
        Wheel diameter D [m].
    max_net_torque_nm : float
        Maximum net engine torque [N m].
    engine_power_w : float
        Engine power [W].
    engine_rpm : float
        Engine speed [rpm].
    main_drive_ratio : float
        Main drive ratio [-].
    loads_n : tuple of float
        Vehicle loads the papers use [N].
    """

    mass_kg: float
    payload_kg: float
    ground_clearance_m: float
    wheel_base_m: float
    wheel_diameter_m: float
    max_net_torque_nm: float
    engine_power_w: float
    engine_rpm: float
    main_drive_ratio: float
    loads_n: tuple[float, ...]


@dataclass(frozen=True)
class Tyre:
    """The 16.9-24 8PR bias-ply tyre.

    Parameters
    ----------
    designation : str
        Tyre designation, e.g. "16.9-24 8PR".
    width_m : float
        Section width B [m].
    diameter_m : float
        Diameter D [m].
    section_height_m : float
        Section height h [m].
    k_e : float
        Carcass constant k_e of Eq 35 [-].
    """

    designation: str
    width_m: float
    diameter_m: float
    section_height_m: float
    k_e: float


@dataclass(frozen=True)
class Limits:
    """Mobility limits of the papers.

    Parameters
    ----------
    critical_sinkage_m : tuple of float
        Critical sinkages [m].
    critical_pressure_pa : float
        Critical ground pressure [Pa].
    ground_clearance_m : float
        Ground clearance [m].
    critical_slip : float
        Critical slip (fraction).
    """

    critical_sinkage_m: tuple[float, ...]
    critical_pressure_pa: float
    ground_clearance_m: float
    critical_slip: float


@dataclass(frozen=True)
class PathSpec:
    """The test path: its length and the number of survey stations along it.

    Parameters
    ----------
    length_m : float
        Path length [m].
    stations : int
        Number of survey stations.
    mat_thickness_m : float
        Thickness of the surface mat [m].
    """

    length_m: float
    stations: int
    mat_thickness_m: float


@cache
def _raw() -> dict:
    return read_packaged_toml("model", "data/parameters.toml")


def _terrain_props(table: dict, key: str) -> TerrainProperties:
    def get(name: str) -> float:
        return float(table[name][key])

    return TerrainProperties(
        k_p=get("k_p_kn_m3") * 1e3,
        m_m=get("m_m_kn_m3") * 1e3,
        c=get("c_kpa") * 1e3,
        phi=np.deg2rad(get("phi_deg")),
        K_w=get("k_w_cm") * 1e-2,
        gamma=get("bulk_density_g_cm3") * G_N_PER_KG * 1e3,
    )


def terrain_statistics(condition: str) -> TerrainStatistics:
    """Table 1 for one terrain condition.

    Parameters
    ----------
    condition : {'undrained', 'drained'}
        Terrain condition.

    Returns
    -------
    TerrainStatistics
        Moisture, means and standard deviations in SI units.

    Raises
    ------
    ParameterError
        If ``condition`` is not one of the above.
    """
    if condition not in TERRAIN_CONDITIONS:
        raise ParameterError(
            f"terrain: unknown condition {condition!r} (expected one of {', '.join(TERRAIN_CONDITIONS)})"
        )
    table = _raw()["terrain"][condition]
    return TerrainStatistics(
        condition=condition,
        moisture=float(table["moisture_pct"]) / 100.0,
        mean=_terrain_props(table, "mean"),
        sd=_terrain_props(table, "sd"),
    )


def vehicle() -> Vehicle:
    """Table 2 of the papers.

    Returns
    -------
    Vehicle
        The LGP-30 in SI units.
    """
    v = _raw()["vehicle"]
    return Vehicle(
        mass_kg=v["mass_kg"],
        payload_kg=v["payload_kg"],
        ground_clearance_m=v["ground_clearance_m"],
        wheel_base_m=v["wheel_base_m"],
        wheel_diameter_m=v["wheel_diameter_m"],
        max_net_torque_nm=v["max_net_torque_nm"],
        engine_power_w=v["engine_power_kw"] * 1e3,
        engine_rpm=v["engine_rpm"],
        main_drive_ratio=v["main_drive_ratio"],
        loads_n=tuple(x * 1e3 for x in v["loads_kn"]),
    )


def tyre() -> Tyre:
    """The 16.9-24 tyre.

    Returns
    -------
    Tyre
        Its dimensions [m] and k_e.
    """
    t = _raw()["tyre"]
    return Tyre(
        designation=t["designation"],
        width_m=t["width_m"],
        diameter_m=t["diameter_m"],
        section_height_m=t["section_height_m"],
        k_e=t["k_e"],
    )


def limits() -> Limits:
    """The papers' mobility limits.

    Returns
    -------
    Limits
        Critical sinkages, pressure, ground clearance and slip in SI units.
    """
    lim = _raw()["limits"]
    return Limits(
        critical_sinkage_m=tuple(lim["critical_sinkage_m"]),
        critical_pressure_pa=lim["critical_pressure_kpa"] * 1e3,
        ground_clearance_m=lim["ground_clearance_m"],
        critical_slip=lim["critical_slip"],
    )


def path() -> PathSpec:
    """The 200 m test path with its 15 survey stations.

    Returns
    -------
    PathSpec
        Length, stations and mat thickness.
    """
    p = _raw()["path"]
    return PathSpec(length_m=p["length_m"], stations=int(p["stations"]), mat_thickness_m=p["mat_thickness_m"])
