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
    """A scalar or an array as a JSON value: a float, or a (nested) list of floats."""
    arr = np.asarray(value, dtype=float)
    return float(arr) if arr.ndim == 0 else arr.tolist()


@dataclass(frozen=True)
class TerrainProperties:
    """Peat properties at one or more points (scalars or equal-shape arrays), SI units.

    :k_p: underlying peat stiffness [N/m^3]; :m_m: surface mat stiffness [N/m^3];
    :c: cohesion [Pa]; :phi: internal friction angle [rad]; :K_w: shear deformation modulus [m];
    :gamma: bulk unit weight [N/m^3].
    """

    k_p: np.ndarray | float
    m_m: np.ndarray | float
    c: np.ndarray | float
    phi: np.ndarray | float
    K_w: np.ndarray | float
    gamma: np.ndarray | float

    def as_dict(self) -> dict[str, float | list[float]]:
        """The properties with unit-suffixed names (for JSON output)."""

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
    """Table 1 for one terrain condition: means and standard deviations in SI units."""

    condition: str
    moisture: float
    mean: TerrainProperties
    sd: TerrainProperties


@dataclass(frozen=True)
class Vehicle:
    """Table 2: the Seladang LGP-30 (SI units)."""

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
    """The 16.9-24 8PR bias-ply tyre: width B, diameter D, section height h [m], k_e of Eq 35."""

    designation: str
    width_m: float
    diameter_m: float
    section_height_m: float
    k_e: float


@dataclass(frozen=True)
class Limits:
    """Mobility limits of the papers: critical sinkages [m], pressure [Pa], clearance [m], slip."""

    critical_sinkage_m: tuple[float, ...]
    critical_pressure_pa: float
    ground_clearance_m: float
    critical_slip: float


@dataclass(frozen=True)
class PathSpec:
    """The test path: its length [m] and the number of survey stations along it."""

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
    """Table 1 for ``condition`` ('undrained' or 'drained')."""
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
    """Table 2 of the papers."""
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
    """The 16.9-24 tyre."""
    t = _raw()["tyre"]
    return Tyre(
        designation=t["designation"],
        width_m=t["width_m"],
        diameter_m=t["diameter_m"],
        section_height_m=t["section_height_m"],
        k_e=t["k_e"],
    )


def limits() -> Limits:
    """The papers' mobility limits."""
    lim = _raw()["limits"]
    return Limits(
        critical_sinkage_m=tuple(lim["critical_sinkage_m"]),
        critical_pressure_pa=lim["critical_pressure_kpa"] * 1e3,
        ground_clearance_m=lim["ground_clearance_m"],
        critical_slip=lim["critical_slip"],
    )


def path() -> PathSpec:
    """The 200 m test path with its 15 survey stations."""
    p = _raw()["path"]
    return PathSpec(length_m=p["length_m"], stations=int(p["stations"]), mat_thickness_m=p["mat_thickness_m"])
