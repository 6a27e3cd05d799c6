"""P2 Eqs 1-2: the normal ground pressure of peat and the sinkage under a contact pressure.

Reference: P2 = Ataur et al., Open Transportation Journal 3 (2009), Sect 2.1-2.2, after
Wong, Radforth & Preston-Thomas (1982) for the mat-on-peat pressure-sinkage law.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from model.errors import ParameterError


def hydraulic_diameter(width_m: ArrayLike, length_m: ArrayLike, mode: str = "paper") -> np.ndarray:
    """Hydraulic diameter D_h of P2 Eq 1.

    Parameters
    ----------
    width_m : array_like
        Contact width B [m].
    length_m : array_like
        Contact length H [m].
    mode : {'paper', 'wong'}, default 'paper'
        ``"paper"``: D_h = B H / (B + H), as P2 prints it; ``"wong"``: D_h = 2 B H / (B + H), the
        hydraulic diameter 4A/perimeter of a B x H rectangle (Wong et al. 1982), twice the printed one.

    Returns
    -------
    numpy.ndarray
        Hydraulic diameter D_h [m].

    Raises
    ------
    ParameterError
        If ``mode`` is not one of the above.
    """
    b, h = np.asarray(width_m, dtype=float), np.asarray(length_m, dtype=float)
    factors = {"paper": 1.0, "wong": 2.0}
    if mode not in factors:
        raise ParameterError(f"dh_mode: unknown value {mode!r} (expected one of {', '.join(factors)})")
    return factors[mode] * b * h / (b + h)


def ground_pressure(z_m: ArrayLike, k_p: ArrayLike, m_m: ArrayLike, d_h_m: ArrayLike) -> np.ndarray:
    """Normal ground pressure of peat (P2 Eq 1).

    p_g = k_p z + (4 / D_h) m_m z^2.

    Parameters
    ----------
    z_m : array_like
        Sinkage z [m].
    k_p : array_like
        Underlying peat stiffness k_p [N/m^3].
    m_m : array_like
        Surface mat stiffness m_m [N/m^3].
    d_h_m : array_like
        Hydraulic diameter D_h [m].

    Returns
    -------
    numpy.ndarray
        Ground pressure p_g [Pa].
    """
    z = np.asarray(z_m, dtype=float)
    return np.asarray(k_p) * z + 4.0 / np.asarray(d_h_m) * np.asarray(m_m) * z**2


def sinkage_eq2(pressure_pa: ArrayLike, k_p: ArrayLike, m_m: ArrayLike, d_h_m: ArrayLike) -> np.ndarray:
    """Sinkage z0 under the contact pressure P_vc, the positive root of Eq 1 (P2 Eq 2).

    P2 prints z0 = [-a + sqrt(a^2 + D_h P_vc / m_m)] / 2 with a = k_p D_h / (4 m_m); it is evaluated
    in the equivalent cancellation-free form z0 = 2 P_vc / (k_p + sqrt(k_p^2 + 16 m_m P_vc / D_h)),
    which is finite as m_m -> 0 (z0 -> P_vc / k_p).

    Parameters
    ----------
    pressure_pa : array_like
        Contact pressure P_vc [Pa].
    k_p : array_like
        Underlying peat stiffness k_p [N/m^3].
    m_m : array_like
        Surface mat stiffness m_m [N/m^3].
    d_h_m : array_like
        Hydraulic diameter D_h [m].

    Returns
    -------
    numpy.ndarray
        Sinkage z0 [m].
    """
    p = np.asarray(pressure_pa, dtype=float)
    k = np.asarray(k_p, dtype=float)
    return 2.0 * p / (k + np.sqrt(k**2 + 16.0 * np.asarray(m_m) * p / np.asarray(d_h_m)))
