"""Tyre deflection, contact length and width of the 16.9-24 8PR at reduced inflation (vectorised, SI).

The papers give no link between inflation pressure and deflection (model-notes A7, A8, section 7.4).
This module supplies one, documented in ``docs/plant.md`` and parameterised in
``model/data/tyre_model.toml``:

- Deflection (air + carcass stiffness, Bekker's p_i + p_c concept with the contact area of a toroidal
  tyre on a hard surface, A = pi delta sqrt(D B)):
  ``delta = W_t / (pi sqrt(D B) (p_i + p_c))``, ``p_i = p_i0 (1 - reduction)``.
- Contact length (P2 Eq 11): ``H = 2 sqrt(delta (D - delta))``.
- Contact width: ``b = B (1 + k_b delta / h)``: a bias tyre bulges a little. The papers' "+35 % width
  after a 15 % inflation drop" is not physical (the section width of a tyre barely changes) and is not
  reproduced; this law gives about +0.4 % width and +7 % length for that drop.
- Rolling radius: ``r = D/2 - delta / 3`` (the usual approximation for bias tyres).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache

import numpy as np

from model import kinematics, parameters
from model.errors import ParameterError
from model.tomlfile import read_packaged_toml

MAX_INFLATION_REDUCTION = 0.5


@dataclass(frozen=True)
class TyreLaw:
    """Constants of the deflection law (``model/data/tyre_model.toml``), SI units.

    Parameters
    ----------
    nominal_inflation_pa : float
        Nominal inflation pressure p_i0 [Pa].
    carcass_pressure_pa : float
        Carcass pressure p_c [Pa].
    bulge_coefficient : float
        Bulge coefficient k_b [-].
    rolling_radius_divisor : float
        Rolling-radius divisor [-]: r = D/2 - delta / divisor.
    """

    nominal_inflation_pa: float
    carcass_pressure_pa: float
    bulge_coefficient: float
    rolling_radius_divisor: float


@dataclass(frozen=True)
class TyreContact:
    """Contact geometry of one loaded tyre (scalars, or arrays of the broadcast input shape).

    Parameters
    ----------
    deflection_m : numpy.ndarray or float
        Tyre deflection delta [m].
    width_m : numpy.ndarray or float
        Contact width b [m].
    contact_length_m : numpy.ndarray or float
        Contact length H [m].
    rolling_radius_m : numpy.ndarray or float
        Rolling radius r [m].
    """

    deflection_m: np.ndarray | float
    width_m: np.ndarray | float
    contact_length_m: np.ndarray | float
    rolling_radius_m: np.ndarray | float


@cache
def tyre_law() -> TyreLaw:
    """The constants of ``model/data/tyre_model.toml`` in SI units.

    Returns
    -------
    TyreLaw
        The deflection-law constants (read once, cached).
    """
    raw = read_packaged_toml("model", "data/tyre_model.toml")["tyre_model"]
    return TyreLaw(
        nominal_inflation_pa=raw["nominal_inflation_kpa"] * 1e3,
        carcass_pressure_pa=raw["carcass_pressure_kpa"] * 1e3,
        bulge_coefficient=raw["bulge_coefficient"],
        rolling_radius_divisor=raw["rolling_radius_divisor"],
    )


def _out(value: np.ndarray) -> np.ndarray | float:
    return float(value) if value.ndim == 0 else value


def contact_length(deflection_m: np.ndarray | float, diameter_m: float) -> np.ndarray | float:
    """Contact length of the flat, P2 Eq 11 (:func:`model.kinematics.contact_length`).

    Parameters
    ----------
    deflection_m : numpy.ndarray or float
        Tyre deflection delta [m].
    diameter_m : float
        Tyre diameter D [m].

    Returns
    -------
    numpy.ndarray or float
        Contact length H [m], a float for a scalar deflection.
    """
    return _out(kinematics.contact_length(deflection_m, diameter_m))


def tyre_pressure(inflation_reduction: np.ndarray | float, law: TyreLaw | None = None) -> np.ndarray | float:
    """Pressure the tyre exerts on a hard surface, inflation plus carcass pressure (Bekker's p_i + p_c).

    p = p_i0 (1 - reduction) + p_c.

    Parameters
    ----------
    inflation_reduction : numpy.ndarray or float
        Fractional reduction of the inflation pressure from nominal [-].
    law : TyreLaw, optional
        Deflection-law constants; default ``tyre_law()``.

    Returns
    -------
    numpy.ndarray or float
        Pressure p_i + p_c [Pa], a float for a scalar reduction.
    """
    law = tyre_law() if law is None else law
    reduction = np.asarray(inflation_reduction, dtype=float)
    return _out(law.nominal_inflation_pa * (1.0 - reduction) + law.carcass_pressure_pa)


def tyre_contact(
    inflation_reduction: np.ndarray | float,
    load_per_tyre_n: np.ndarray | float,
    tyre: parameters.Tyre | None = None,
    law: TyreLaw | None = None,
) -> TyreContact:
    """Contact geometry of one tyre at an inflation reduction and a load.

    Parameters
    ----------
    inflation_reduction : numeric
        Fractional reduction of the inflation pressure from nominal, in [0, 0.5) [-].
    load_per_tyre_n : numeric
        Vertical load W_t on the tyre, > 0 [N].
    tyre : Tyre, optional
        Diameter D, width B and section height h; default ``parameters.tyre()``.
    law : TyreLaw, optional
        Deflection-law constants; default ``tyre_law()``.

    Returns
    -------
    TyreContact
        delta = W_t / (pi sqrt(D B) (p_i0 (1 - reduction) + p_c)), b = B (1 + k_b delta/h),
        H = 2 sqrt(delta (D - delta)), r = D/2 - delta/3.
    """
    tyre = parameters.tyre() if tyre is None else tyre
    law = tyre_law() if law is None else law
    reduction = np.asarray(inflation_reduction, dtype=float)
    load = np.asarray(load_per_tyre_n, dtype=float)
    if not np.all((reduction >= 0.0) & (reduction < MAX_INFLATION_REDUCTION)):
        raise ParameterError(
            f"tyre: inflation_reduction must be in [0, {MAX_INFLATION_REDUCTION}), got {inflation_reduction}"
        )
    if not np.all(load > 0.0):
        raise ParameterError(f"tyre: load_per_tyre_n must be > 0 N, got {load_per_tyre_n}")
    diameter, width = tyre.diameter_m, tyre.width_m
    pressure = tyre_pressure(reduction, law)
    deflection = load / (math.pi * math.sqrt(diameter * width) * pressure)
    if not np.all(deflection < tyre.section_height_m):
        raise ParameterError(
            f"tyre: load_per_tyre_n {load_per_tyre_n} N deflects the tyre beyond its section height "
            f"{tyre.section_height_m} m"
        )
    return TyreContact(
        deflection_m=_out(deflection),
        width_m=_out(width * (1.0 + law.bulge_coefficient * deflection / tyre.section_height_m)),
        contact_length_m=contact_length(deflection, diameter),
        rolling_radius_m=_out(diameter / 2.0 - deflection / law.rolling_radius_divisor),
    )
