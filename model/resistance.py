"""P2 Eqs 32-35: motion resistance from terrain compaction, bulldozing and tyre deformation.

Symbols: B width [m]; z0 sinkage [m]; k_p, m_m stiffnesses [N/m^3]; D_h hydraulic diameter [m];
gamma bulk unit weight [N/m^3]; c cohesion [Pa]; phi friction angle [rad]; D diameter [m];
delta deflection [m]; h section height [m]; forces [N]. n_ruts is P2's printed factor 2 in "2B".
Reference: P2 Sect 2.5 (after Bekker 1969 and Bekker & Semonin 1975).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike


def compaction(sinkage_m: ArrayLike, width_m: ArrayLike, k_p, m_m, d_h_m, n_ruts: int = 2) -> np.ndarray:
    """Eq 33: R_c = n_ruts B (k_p z0^2 / 2 + 4 m_m z0^3 / (3 D_h)) [N], the integral of Eq 32."""
    z0 = np.asarray(sinkage_m, dtype=float)
    per_rut = np.asarray(k_p) * z0**2 / 2.0 + 4.0 / (3.0 * np.asarray(d_h_m)) * np.asarray(m_m) * z0**3
    return n_ruts * np.asarray(width_m) * per_rut


def bulldozing(sinkage_m: ArrayLike, width_m: ArrayLike, gamma, cohesion_pa, phi_rad, n_ruts: int = 2):
    """Eq 34: R_b = n_ruts B [gamma z0^2 tan^2(45 deg + phi/2) + c z0 tan(45 deg + phi/2)] [N].

    SI throughout (P2 writes "z0 in cm", which would give 912 "kN" for 0.39 kN, A25); gamma is
    Table 1's bulk density as a unit weight.
    """
    z0 = np.asarray(sinkage_m, dtype=float)
    t = np.tan(np.pi / 4.0 + np.asarray(phi_rad) / 2.0)
    return (
        n_ruts * np.asarray(width_m) * (np.asarray(gamma) * z0**2 * t**2 + np.asarray(cohesion_pa) * z0 * t)
    )


def contact_angle_deg(deflection_m: ArrayLike, diameter_m: ArrayLike) -> np.ndarray:
    """Eq 35: alpha = acos((D - 2 delta) / D) [degrees]."""
    d = np.asarray(diameter_m, dtype=float)
    return np.degrees(np.arccos((d - 2.0 * np.asarray(deflection_m)) / d))


def carcass_strain(deflection_m: ArrayLike, section_height_m: ArrayLike, k_e: float) -> np.ndarray:
    """Eq 35: epsilon = 1 - exp(-k_e delta / h); k_e = 7 radial, 15 bias ply (Wong 2001)."""
    return -np.expm1(-k_e * np.asarray(deflection_m, dtype=float) / np.asarray(section_height_m))


def tyre_deformation(
    pressure_pa,
    width_m,
    diameter_m,
    deflection_m,
    section_height_m,
    k_e: float,
    coefficient: float = 3.58,
    alpha_factor: float = 0.035,
) -> np.ndarray:
    """Eq 35: R_h = coefficient B D^2 p_g eps (alpha_factor alpha - sin 2 alpha) / (alpha (D - 2 delta)) [N].

    One tyre; alpha in degrees (so alpha_factor alpha ~ 2 alpha in radians). P2 prints 3.58 and
    0.035; Bekker-Semonin/Wong have 3.581 and 0.0349 ~ pi/90 (A26).
    """
    d = np.asarray(diameter_m, dtype=float)
    delta = np.asarray(deflection_m, dtype=float)
    alpha = contact_angle_deg(delta, d)
    eps = carcass_strain(delta, section_height_m, k_e)
    shape = (alpha_factor * alpha - np.sin(np.radians(2.0 * alpha))) / (alpha * (d - 2.0 * delta))
    return coefficient * np.asarray(width_m) * d**2 * np.asarray(pressure_pa) * eps * shape
