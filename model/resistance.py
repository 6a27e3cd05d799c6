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
    """Compaction resistance, the integral of Eq 32 (P2 Eq 33).

    R_c = n_ruts B (k_p z0^2 / 2 + 4 m_m z0^3 / (3 D_h)).

    Parameters
    ----------
    sinkage_m : array_like
        Sinkage z0 [m].
    width_m : array_like
        Contact width B [m].
    k_p : array_like
        Underlying peat stiffness k_p [N/m^3].
    m_m : array_like
        Surface mat stiffness m_m [N/m^3].
    d_h_m : array_like
        Hydraulic diameter D_h [m].
    n_ruts : int, default 2
        Number of ruts, P2's printed factor 2 in "2B".

    Returns
    -------
    numpy.ndarray
        Compaction resistance R_c [N].
    """
    z0 = np.asarray(sinkage_m, dtype=float)
    per_rut = np.asarray(k_p) * z0**2 / 2.0 + 4.0 / (3.0 * np.asarray(d_h_m)) * np.asarray(m_m) * z0**3
    return n_ruts * np.asarray(width_m) * per_rut


def bulldozing(sinkage_m: ArrayLike, width_m: ArrayLike, gamma, cohesion_pa, phi_rad, n_ruts: int = 2):
    """Bulldozing resistance (P2 Eq 34).

    R_b = n_ruts B [gamma z0^2 tan^2(45 deg + phi/2) + c z0 tan(45 deg + phi/2)]. SI throughout (P2
    writes "z0 in cm", which would give 912 "kN" for 0.39 kN, A25).

    Parameters
    ----------
    sinkage_m : array_like
        Sinkage z0 [m].
    width_m : array_like
        Contact width B [m].
    gamma : array_like
        Bulk unit weight gamma [N/m^3], Table 1's bulk density as a unit weight.
    cohesion_pa : array_like
        Cohesion c [Pa].
    phi_rad : array_like
        Friction angle phi [rad].
    n_ruts : int, default 2
        Number of ruts, P2's printed factor 2 in "2B".

    Returns
    -------
    numpy.ndarray
        Bulldozing resistance R_b [N].
    """
    z0 = np.asarray(sinkage_m, dtype=float)
    t = np.tan(np.pi / 4.0 + np.asarray(phi_rad) / 2.0)
    return (
        n_ruts * np.asarray(width_m) * (np.asarray(gamma) * z0**2 * t**2 + np.asarray(cohesion_pa) * z0 * t)
    )


def contact_angle_deg(deflection_m: ArrayLike, diameter_m: ArrayLike) -> np.ndarray:
    """Contact angle of the deflected tyre (P2 Eq 35).

    alpha = acos((D - 2 delta) / D).

    Parameters
    ----------
    deflection_m : array_like
        Tyre deflection delta [m].
    diameter_m : array_like
        Tyre diameter D [m].

    Returns
    -------
    numpy.ndarray
        Contact angle alpha [degrees].
    """
    d = np.asarray(diameter_m, dtype=float)
    return np.degrees(np.arccos((d - 2.0 * np.asarray(deflection_m)) / d))


def carcass_strain(deflection_m: ArrayLike, section_height_m: ArrayLike, k_e: float) -> np.ndarray:
    """Carcass strain of the tyre (P2 Eq 35).

    epsilon = 1 - exp(-k_e delta / h).

    Parameters
    ----------
    deflection_m : array_like
        Tyre deflection delta [m].
    section_height_m : array_like
        Tyre section height h [m].
    k_e : float
        Carcass constant k_e: 7 radial, 15 bias ply (Wong 2001).

    Returns
    -------
    numpy.ndarray
        Strain epsilon (dimensionless).
    """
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
    """Motion resistance from the deformation of one tyre (P2 Eq 35).

    R_h = coefficient B D^2 p_g eps (alpha_factor alpha - sin 2 alpha) / (alpha (D - 2 delta)), alpha in
    degrees (so alpha_factor alpha ~ 2 alpha in radians).

    Parameters
    ----------
    pressure_pa : array_like
        Ground pressure p_g [Pa].
    width_m : array_like
        Contact width B [m].
    diameter_m : array_like
        Tyre diameter D [m].
    deflection_m : array_like
        Tyre deflection delta [m].
    section_height_m : array_like
        Tyre section height h [m].
    k_e : float
        Carcass constant k_e of `carcass_strain`.
    coefficient : float, default 3.58
        Leading coefficient as P2 prints it; Bekker-Semonin/Wong have 3.581 (A26).
    alpha_factor : float, default 0.035
        Factor of alpha as P2 prints it; Bekker-Semonin/Wong have 0.0349 ~ pi/90 (A26).

    Returns
    -------
    numpy.ndarray
        Tyre deformation resistance R_h [N].
    """
    d = np.asarray(diameter_m, dtype=float)
    delta = np.asarray(deflection_m, dtype=float)
    alpha = contact_angle_deg(delta, d)
    eps = carcass_strain(delta, section_height_m, k_e)
    shape = (alpha_factor * alpha - np.sin(np.radians(2.0 * alpha))) / (alpha * (d - 2.0 * delta))
    return coefficient * np.asarray(width_m) * d**2 * np.asarray(pressure_pa) * eps * shape
