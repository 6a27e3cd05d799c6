"""P2 Eqs 22-28: the load carried by the arc BC of the tyre and the vertical equilibrium.

Symbols: B width [m]; D diameter [m]; H contact length [m]; delta deflection [m]; z0 sinkage [m];
k_p, m_m stiffnesses [N/m^3]; D_h hydraulic diameter [m]; loads [N]. The substitution of Eqs 23-25
is s = z0 + delta - z = p^2 with x ~ sqrt(D s) (P2 drops the -s^2 term of Eq 15), so that
|dx| = sqrt(D) dp and W_BC = B sqrt(D) int_{sqrt(delta)}^{sqrt(z0 + delta)} p_g(z0 + delta - p^2) dp.
Reference: P2 Sect 2.4.
"""

from __future__ import annotations

import numpy as np

from model.errors import ParameterError
from model.pressure import ground_pressure

W_BC_MODES = ("corrected", "corrected_mm", "exact", "printed")
_GAUSS_NODES, _GAUSS_WEIGHTS = np.polynomial.legendre.leggauss(32)
_BISECTION_STEPS = 60


def w_bc_kp(sinkage_m, deflection_m, width_m, diameter_m, k_p) -> np.ndarray:
    """Load on the arc BC from k_p, P2 Eq 27 corrected.

    W_BC = B k_p sqrt(D) (2/3) [(z0 + delta)^(3/2) - delta^(1/2) (delta + 1.5 z0)]: the k_p part of
    Eq 25 (Eq 26) integrated correctly; always >= 0 (A18).

    Parameters
    ----------
    sinkage_m : array_like
        Sinkage z0 [m].
    deflection_m : array_like
        Tyre deflection delta [m].
    width_m : array_like
        Contact width B [m].
    diameter_m : array_like
        Tyre diameter D [m].
    k_p : array_like
        Underlying peat stiffness k_p [N/m^3].

    Returns
    -------
    numpy.ndarray
        Load W_BC on the arc BC [N].
    """
    z0, delta = np.asarray(sinkage_m, dtype=float), np.asarray(deflection_m, dtype=float)
    bracket = (z0 + delta) ** 1.5 - np.sqrt(delta) * (delta + 1.5 * z0)
    return np.asarray(width_m) * np.asarray(k_p) * np.sqrt(diameter_m) * (2.0 / 3.0) * bracket


def w_bc_mat(sinkage_m, deflection_m, width_m, diameter_m, m_m, d_h_m) -> np.ndarray:
    """Load on the arc BC from m_m, P2 Eq 25's m_m part in closed form with the factor B restored (A16).

    W_BC,m = B (4 m_m / D_h) sqrt(D) [(8/15) a^(5/2) - delta^(1/2) (a^2 - (2/3) a delta + delta^2/5)],
    a = z0 + delta.

    Parameters
    ----------
    sinkage_m : array_like
        Sinkage z0 [m].
    deflection_m : array_like
        Tyre deflection delta [m].
    width_m : array_like
        Contact width B [m].
    diameter_m : array_like
        Tyre diameter D [m].
    m_m : array_like
        Surface mat stiffness m_m [N/m^3].
    d_h_m : array_like
        Hydraulic diameter D_h [m].

    Returns
    -------
    numpy.ndarray
        Load W_BC,m on the arc BC [N].
    """
    delta = np.asarray(deflection_m, dtype=float)
    a = np.asarray(sinkage_m, dtype=float) + delta
    bracket = (8.0 / 15.0) * a**2.5 - np.sqrt(delta) * (a**2 - (2.0 / 3.0) * a * delta + delta**2 / 5.0)
    return np.asarray(width_m) * 4.0 * np.asarray(m_m) / np.asarray(d_h_m) * np.sqrt(diameter_m) * bracket


def w_bc_printed(sinkage_m, deflection_m, width_m, diameter_m, k_p) -> np.ndarray:
    """Load on the arc BC from k_p, P2 Eq 27 as printed.

    W_BC = B k_p sqrt(D) [(2/3) delta^(1/2) (delta + 1.5 z0) - (2/3) (delta + z0)^(2/3)]: wrong sign and
    exponent 2/3 for 3/2 (A18), negative for every z0 + delta <= D/2. Kept as an option.

    Parameters
    ----------
    sinkage_m : array_like
        Sinkage z0 [m].
    deflection_m : array_like
        Tyre deflection delta [m].
    width_m : array_like
        Contact width B [m].
    diameter_m : array_like
        Tyre diameter D [m].
    k_p : array_like
        Underlying peat stiffness k_p [N/m^3].

    Returns
    -------
    numpy.ndarray
        Load W_BC on the arc BC [N].
    """
    z0, delta = np.asarray(sinkage_m, dtype=float), np.asarray(deflection_m, dtype=float)
    bracket = (2.0 / 3.0) * np.sqrt(delta) * (delta + 1.5 * z0) - (2.0 / 3.0) * (delta + z0) ** (2.0 / 3.0)
    return np.asarray(width_m) * np.asarray(k_p) * np.sqrt(diameter_m) * bracket


def w_bc_exact(sinkage_m, deflection_m, width_m, diameter_m, k_p, m_m, d_h_m) -> np.ndarray:
    """Load on the arc BC, P2 Eq 22 over the exact arc of Eq 15 (no term dropped).

    W_BC = B int p_g |dx|. With s = p^2 and x = sqrt(s (D - s)): |dx/dp| = (D - 2 p^2) / sqrt(D - p^2).
    Evaluated with 32-point Gauss-Legendre quadrature on p in [sqrt(delta), sqrt(z0 + delta)] (smooth
    integrand).

    Parameters
    ----------
    sinkage_m : array_like
        Sinkage z0 [m].
    deflection_m : array_like
        Tyre deflection delta [m].
    width_m : array_like
        Contact width B [m].
    diameter_m : array_like
        Tyre diameter D [m].
    k_p : array_like
        Underlying peat stiffness k_p [N/m^3].
    m_m : array_like
        Surface mat stiffness m_m [N/m^3].
    d_h_m : array_like
        Hydraulic diameter D_h [m].

    Returns
    -------
    numpy.ndarray
        Load W_BC on the arc BC [N].
    """
    z0, delta = np.asarray(sinkage_m, dtype=float), np.asarray(deflection_m, dtype=float)
    d = np.asarray(diameter_m, dtype=float)
    lo, hi = np.sqrt(delta), np.sqrt(z0 + delta)
    half, mid = (hi - lo) / 2.0, (hi + lo) / 2.0
    p = mid[..., None] + half[..., None] * _GAUSS_NODES
    pg = ground_pressure(
        (z0 + delta)[..., None] - p**2,
        np.asarray(k_p)[..., None],
        np.asarray(m_m)[..., None],
        np.asarray(d_h_m)[..., None],
    )
    dx_dp = (d[..., None] - 2.0 * p**2) / np.sqrt(d[..., None] - p**2)
    return np.asarray(width_m) * half * np.sum(_GAUSS_WEIGHTS * pg * dx_dp, axis=-1)


def arc_load(sinkage_m, deflection_m, width_m, diameter_m, k_p, m_m, d_h_m, mode: str = "corrected"):
    """Load W_BC on the arc BC of P2 Eqs 22-27 under the reading ``mode``.

    Parameters
    ----------
    sinkage_m : array_like
        Sinkage z0 [m].
    deflection_m : array_like
        Tyre deflection delta [m].
    width_m : array_like
        Contact width B [m].
    diameter_m : array_like
        Tyre diameter D [m].
    k_p : array_like
        Underlying peat stiffness k_p [N/m^3].
    m_m : array_like
        Surface mat stiffness m_m [N/m^3].
    d_h_m : array_like
        Hydraulic diameter D_h [m].
    mode : {'corrected', 'corrected_mm', 'exact', 'printed'}, default 'corrected'
        Reading of W_BC (see :class:`model.reading.Reading`): `w_bc_kp`, `w_bc_kp` + `w_bc_mat`,
        `w_bc_exact` or `w_bc_printed`.

    Returns
    -------
    numpy.ndarray
        Load W_BC on the arc BC [N].

    Raises
    ------
    ParameterError
        If ``mode`` is not one of the above.
    """
    if mode == "corrected":
        return w_bc_kp(sinkage_m, deflection_m, width_m, diameter_m, k_p)
    if mode == "corrected_mm":
        return w_bc_kp(sinkage_m, deflection_m, width_m, diameter_m, k_p) + w_bc_mat(
            sinkage_m, deflection_m, width_m, diameter_m, m_m, d_h_m
        )
    if mode == "exact":
        z0, delta, b, d, kp, mm, dh = np.broadcast_arrays(
            *(
                np.asarray(v, dtype=float)
                for v in (sinkage_m, deflection_m, width_m, diameter_m, k_p, m_m, d_h_m)
            )
        )
        return w_bc_exact(z0, delta, b, d, kp, mm, dh)
    if mode == "printed":
        return w_bc_printed(sinkage_m, deflection_m, width_m, diameter_m, k_p)
    raise ParameterError(f"w_bc: unknown value {mode!r} (expected one of {', '.join(W_BC_MODES)})")


def vertical_load(sinkage_m, deflection_m, width_m, diameter_m, length_m, k_p, m_m, d_h_m, mode="corrected"):
    """Load one patch carries at sinkage z0 (P2 Eq 28).

    W = B H p_g(z0) + W_BC.

    Parameters
    ----------
    sinkage_m : array_like
        Sinkage z0 [m].
    deflection_m : array_like
        Tyre deflection delta [m].
    width_m : array_like
        Contact width B [m].
    diameter_m : array_like
        Tyre diameter D [m].
    length_m : array_like
        Contact length H [m].
    k_p : array_like
        Underlying peat stiffness k_p [N/m^3].
    m_m : array_like
        Surface mat stiffness m_m [N/m^3].
    d_h_m : array_like
        Hydraulic diameter D_h [m].
    mode : {'corrected', 'corrected_mm', 'exact', 'printed'}, default 'corrected'
        Reading of W_BC (see :class:`model.reading.Reading`): `w_bc_kp`, `w_bc_kp` + `w_bc_mat`,
        `w_bc_exact` or `w_bc_printed`.

    Returns
    -------
    numpy.ndarray
        Vertical load W [N].
    """
    flat = np.asarray(width_m) * np.asarray(length_m) * ground_pressure(sinkage_m, k_p, m_m, d_h_m)
    return flat + arc_load(sinkage_m, deflection_m, width_m, diameter_m, k_p, m_m, d_h_m, mode)


def sinkage_eq28(load_n, deflection_m, width_m, diameter_m, length_m, k_p, m_m, d_h_m, mode="corrected"):
    """Sinkage z0 that solves P2 Eq 28 for the patch load W, on 0 < z0 <= D/2 - delta.

    Vectorised bisection (60 halvings).

    Parameters
    ----------
    load_n : array_like
        Patch load W [N].
    deflection_m : array_like
        Tyre deflection delta [m].
    width_m : array_like
        Contact width B [m].
    diameter_m : array_like
        Tyre diameter D [m].
    length_m : array_like
        Contact length H [m].
    k_p : array_like
        Underlying peat stiffness k_p [N/m^3].
    m_m : array_like
        Surface mat stiffness m_m [N/m^3].
    d_h_m : array_like
        Hydraulic diameter D_h [m].
    mode : {'corrected', 'corrected_mm', 'exact', 'printed'}, default 'corrected'
        Reading of W_BC (see :class:`model.reading.Reading`): `w_bc_kp`, `w_bc_kp` + `w_bc_mat`,
        `w_bc_exact` or `w_bc_printed`.

    Returns
    -------
    numpy.ndarray
        Sinkage z0 [m]; NaN where Eq 28 has no root in that interval (e.g. with the printed Eq 27,
        whose negative W_BC can exceed the flat's load).
    """
    args = np.broadcast_arrays(
        *(
            np.asarray(v, dtype=float)
            for v in (load_n, deflection_m, width_m, diameter_m, length_m, k_p, m_m, d_h_m)
        )
    )
    w, delta, b, d, h, kp, mm, dh = args
    lo, hi = np.zeros_like(w), d / 2.0 - delta

    def excess(z):
        return vertical_load(z, delta, b, d, h, kp, mm, dh, mode) - w

    solvable = (excess(hi) >= 0.0) & (w > 0.0)
    for _ in range(_BISECTION_STEPS):
        mid = (lo + hi) / 2.0
        above = excess(mid) >= 0.0
        hi = np.where(above, mid, hi)
        lo = np.where(above, lo, mid)
    return np.where(solvable, (lo + hi) / 2.0, np.nan)
