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
    """Mohr-Coulomb shear strength (P2 Eq 29).

    tau_max = c + sigma tan(phi).

    Parameters
    ----------
    cohesion_pa : array_like
        Cohesion c [Pa].
    normal_stress_pa : array_like
        Normal stress sigma [Pa].
    phi_rad : array_like
        Friction angle phi [rad].

    Returns
    -------
    numpy.ndarray
        Shear strength tau_max [Pa].
    """
    return np.asarray(cohesion_pa) + np.asarray(normal_stress_pa) * np.tan(phi_rad)


def shear_stress_peaked(displacement_m: ArrayLike, k_w_m: ArrayLike, tau_max_pa: ArrayLike) -> np.ndarray:
    """Shear stress of Wong's peaked muskeg law (P2 Eq 29).

    tau = tau_max (j / K_w) exp(1 - j / K_w); the peak tau_max lies at j = K_w.

    Parameters
    ----------
    displacement_m : array_like
        Shear displacement j [m].
    k_w_m : array_like
        Shear deformation modulus K_w [m].
    tau_max_pa : array_like
        Shear strength tau_max [Pa].

    Returns
    -------
    numpy.ndarray
        Shear stress tau [Pa].

    References
    ----------
    P2 Sect 2.4, Eq 29; J. Y. Wong, Theory of Ground Vehicles (2001).
    """
    r = np.asarray(displacement_m, dtype=float) / np.asarray(k_w_m)
    return np.asarray(tau_max_pa) * r * np.exp(1.0 - r)


def shear_stress_janosi(displacement_m: ArrayLike, k_w_m: ArrayLike, tau_max_pa: ArrayLike) -> np.ndarray:
    """Shear stress of the Janosi-Hanamoto law (monotonic; not the paper's law).

    tau = tau_max (1 - exp(-j / K_w)).

    Parameters
    ----------
    displacement_m : array_like
        Shear displacement j [m].
    k_w_m : array_like
        Shear deformation modulus K_w [m].
    tau_max_pa : array_like
        Shear strength tau_max [Pa].

    Returns
    -------
    numpy.ndarray
        Shear stress tau [Pa].

    References
    ----------
    Janosi & Hanamoto (1961).
    """
    r = np.asarray(displacement_m, dtype=float) / np.asarray(k_w_m)
    return -np.asarray(tau_max_pa) * np.expm1(-r)


def peaked_bracket(u: ArrayLike) -> np.ndarray:
    """Bracket of P2 Eq 31, the mean of tau / tau_max over the patch for the peaked law.

    b(U) = (K/(iL)) e - (1 + K/(iL)) e^(1 - iL/K) = (e/U) [1 - (1 + U) e^-U]; b -> e U / 2 as U -> 0,
    b -> e/U for U >> 1 (so F is proportional to 1/i there: F30/F20 -> 2/3).

    Parameters
    ----------
    u : array_like
        U = i L_t / K_w (dimensionless).

    Returns
    -------
    numpy.ndarray
        Bracket b(U) (dimensionless).
    """
    u = np.asarray(u, dtype=float)
    small = u < _SERIES_BELOW
    us = np.where(small, 1.0, u)
    full = np.e / us * (-np.expm1(-us) - us * np.exp(-us))
    series = np.e * (u / 2.0 - u**2 / 3.0 + u**3 / 8.0)
    return np.where(small, series, full)


def janosi_bracket(u: ArrayLike) -> np.ndarray:
    """Janosi-Hanamoto counterpart of the bracket of P2 Eq 31.

    b_J(U) = 1 - (1 - e^-U) / U (-> U/2 as U -> 0).

    Parameters
    ----------
    u : array_like
        U = i L_t / K_w (dimensionless).

    Returns
    -------
    numpy.ndarray
        Bracket b_J(U) (dimensionless).
    """
    u = np.asarray(u, dtype=float)
    small = u < _SERIES_BELOW
    us = np.where(small, 1.0, u)
    full = 1.0 + np.expm1(-us) / us
    series = u / 2.0 - u**2 / 6.0 + u**3 / 24.0
    return np.where(small, series, full)


def shear_bracket(u: ArrayLike, law: str = "wong_peaked") -> np.ndarray:
    """Mean of tau / tau_max over the patch for the shear law ``law``.

    Parameters
    ----------
    u : array_like
        U = i L_t / K_w (dimensionless).
    law : {'wong_peaked', 'janosi'}, default 'wong_peaked'
        Shear law: `peaked_bracket` (P2 Eq 31) or `janosi_bracket`.

    Returns
    -------
    numpy.ndarray
        Bracket b(U) (dimensionless).

    Raises
    ------
    ParameterError
        If ``law`` is not one of the above.
    """
    if law == "wong_peaked":
        return peaked_bracket(u)
    if law == "janosi":
        return janosi_bracket(u)
    raise ParameterError(f"shear: unknown value {law!r} (expected one of {', '.join(SHEAR_LAWS)})")


def traction_area(width_m: ArrayLike, contact_length_m: ArrayLike, x_m: ArrayLike) -> np.ndarray:
    """Traction area (P2 Eq 31).

    A_t = B L_t = B (H/2 + x).

    Parameters
    ----------
    width_m : array_like
        Contact width B [m].
    contact_length_m : array_like
        Contact length H [m].
    x_m : array_like
        Slip displacement x [m].

    Returns
    -------
    numpy.ndarray
        Traction area A_t [m^2].
    """
    return np.asarray(width_m) * (np.asarray(contact_length_m) / 2.0 + np.asarray(x_m))


def shear_force(slip, width_m, length_m, cohesion_pa, normal_stress_pa, phi_rad, k_w_m, law="wong_peaked"):
    """Shear force of one patch (P2 Eq 29).

    F_T = B int_0^L tau(j = i x) dx = B L tau_max b(i L / K_w). P2 prints "2B" (the two tracks of the
    authors' tracked-vehicle model, A6); per patch it is B.

    Parameters
    ----------
    slip : array_like
        Slip i (fraction, A24).
    width_m : array_like
        Contact width B [m].
    length_m : array_like
        Traction length L_t [m].
    cohesion_pa : array_like
        Cohesion c [Pa].
    normal_stress_pa : array_like
        Normal stress sigma [Pa].
    phi_rad : array_like
        Friction angle phi [rad].
    k_w_m : array_like
        Shear deformation modulus K_w [m].
    law : {'wong_peaked', 'janosi'}, default 'wong_peaked'
        Shear law, see `shear_bracket`.

    Returns
    -------
    numpy.ndarray
        Shear force F_T [N].
    """
    tau_max = shear_strength(cohesion_pa, normal_stress_pa, phi_rad)
    length = np.asarray(length_m, dtype=float)
    u = np.asarray(slip, dtype=float) * length / np.asarray(k_w_m)
    return np.asarray(width_m) * length * tau_max * shear_bracket(u, law)


def tractive_effort_eq31(
    slip, width_m, length_m, cohesion_pa, normal_stress_pa, phi_rad, k_w_m, entry_rad, law="wong_peaked"
):
    """Tractive effort of one patch (P2 Eq 31).

    F = A_t (c + sigma tan phi) b(i L_t / K_w) / sin(phi_1): Eq 29's shear force divided by sin(phi_1)
    as P2 prints it (A21). F = F_t + F_n is then not a horizontal quantity and grows without bound as
    phi_1 -> 0.

    Parameters
    ----------
    slip : array_like
        Slip i (fraction, A24).
    width_m : array_like
        Contact width B [m].
    length_m : array_like
        Traction length L_t [m].
    cohesion_pa : array_like
        Cohesion c [Pa].
    normal_stress_pa : array_like
        Normal stress sigma [Pa].
    phi_rad : array_like
        Friction angle phi [rad].
    k_w_m : array_like
        Shear deformation modulus K_w [m].
    entry_rad : array_like
        Entry angle phi_1 [rad].
    law : {'wong_peaked', 'janosi'}, default 'wong_peaked'
        Shear law, see `shear_bracket`.

    Returns
    -------
    numpy.ndarray
        Tractive effort F [N].
    """
    force = shear_force(slip, width_m, length_m, cohesion_pa, normal_stress_pa, phi_rad, k_w_m, law)
    return force / np.sin(entry_rad)
