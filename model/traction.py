"""P2 Eqs 29-31: shear stress, the traction integral and the tractive effort of one contact patch.

Symbols: i slip (fraction, A24); j = i x shear displacement [m]; K_w shear deformation modulus [m];
c cohesion [Pa]; phi friction angle [rad]; sigma normal stress [Pa]; L_t traction length [m];
U = i L_t / K_w. Reference: P2 Sect 2.4 (after Wong 2001 for the peaked muskeg law); Janosi &
Hanamoto (1961) for the monotonic law (beyond the paper).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from model.errors import ParameterError

SHEAR_LAWS = ("wong_peaked", "janosi")
_SERIES_BELOW = 1e-3  # U below which the brackets use their Taylor series (no cancellation)


def shear_strength(cohesion_pa: ArrayLike, normal_stress_pa: ArrayLike, phi_rad: ArrayLike) -> np.ndarray:
    """Mohr-Coulomb tau_max = c + sigma tan(phi) [Pa] (Eq 29)."""
    return np.asarray(cohesion_pa) + np.asarray(normal_stress_pa) * np.tan(phi_rad)


def shear_stress_peaked(displacement_m: ArrayLike, k_w_m: ArrayLike, tau_max_pa: ArrayLike) -> np.ndarray:
    """Eq 29: tau = tau_max (j / K_w) exp(1 - j / K_w) [Pa], Wong's peaked law (peak tau_max at j = K_w)."""
    r = np.asarray(displacement_m, dtype=float) / np.asarray(k_w_m)
    return np.asarray(tau_max_pa) * r * np.exp(1.0 - r)


def shear_stress_janosi(displacement_m: ArrayLike, k_w_m: ArrayLike, tau_max_pa: ArrayLike) -> np.ndarray:
    """Janosi-Hanamoto: tau = tau_max (1 - exp(-j / K_w)) [Pa] (monotonic; not the paper's law)."""
    r = np.asarray(displacement_m, dtype=float) / np.asarray(k_w_m)
    return -np.asarray(tau_max_pa) * np.expm1(-r)


def peaked_bracket(u: ArrayLike) -> np.ndarray:
    """Bracket of Eq 31: b(U) = (K/(iL)) e - (1 + K/(iL)) e^(1 - iL/K) = (e/U) [1 - (1 + U) e^-U].

    The mean of tau / tau_max over the patch for the peaked law; b -> e U / 2 as U -> 0, b -> e/U for
    U >> 1 (so F is proportional to 1/i there: F30/F20 -> 2/3).
    """
    u = np.asarray(u, dtype=float)
    small = u < _SERIES_BELOW
    us = np.where(small, 1.0, u)
    full = np.e / us * (-np.expm1(-us) - us * np.exp(-us))
    series = np.e * (u / 2.0 - u**2 / 3.0 + u**3 / 8.0)
    return np.where(small, series, full)


def janosi_bracket(u: ArrayLike) -> np.ndarray:
    """Janosi-Hanamoto counterpart of the bracket: b_J(U) = 1 - (1 - e^-U) / U (-> U/2 as U -> 0)."""
    u = np.asarray(u, dtype=float)
    small = u < _SERIES_BELOW
    us = np.where(small, 1.0, u)
    full = 1.0 + np.expm1(-us) / us
    series = u / 2.0 - u**2 / 6.0 + u**3 / 24.0
    return np.where(small, series, full)


def shear_bracket(u: ArrayLike, law: str = "wong_peaked") -> np.ndarray:
    """The mean of tau / tau_max over the patch for the shear law ``law``."""
    if law == "wong_peaked":
        return peaked_bracket(u)
    if law == "janosi":
        return janosi_bracket(u)
    raise ParameterError(f"shear: unknown value {law!r} (expected one of {', '.join(SHEAR_LAWS)})")


def traction_area(width_m: ArrayLike, contact_length_m: ArrayLike, x_m: ArrayLike) -> np.ndarray:
    """Eq 31: A_t = B L_t = B (H/2 + x) [m^2]."""
    return np.asarray(width_m) * (np.asarray(contact_length_m) / 2.0 + np.asarray(x_m))


def shear_force(slip, width_m, length_m, cohesion_pa, normal_stress_pa, phi_rad, k_w_m, law="wong_peaked"):
    """Eq 29 for one patch: F_T = B int_0^L tau(j = i x) dx = B L tau_max b(i L / K_w) [N].

    P2 prints "2B" (the two tracks of the authors' tracked-vehicle model, A6); per patch it is B.
    """
    tau_max = shear_strength(cohesion_pa, normal_stress_pa, phi_rad)
    length = np.asarray(length_m, dtype=float)
    u = np.asarray(slip, dtype=float) * length / np.asarray(k_w_m)
    return np.asarray(width_m) * length * tau_max * shear_bracket(u, law)


def tractive_effort_eq31(
    slip, width_m, length_m, cohesion_pa, normal_stress_pa, phi_rad, k_w_m, entry_rad, law="wong_peaked"
):
    """Eq 31: F = A_t (c + sigma tan phi) b(i L_t / K_w) / sin(phi_1) [N], one patch.

    Eq 29's shear force divided by sin(phi_1) as P2 prints it (A21): F = F_t + F_n is then not a
    horizontal quantity and grows without bound as phi_1 -> 0.
    """
    force = shear_force(slip, width_m, length_m, cohesion_pa, normal_stress_pa, phi_rad, k_w_m, law)
    return force / np.sin(entry_rad)
