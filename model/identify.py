"""Soil parameters identified from (slip, tractive force) windows: what can be, and a bounded fit.

Eq 31 (and Eq 29) of P2, for any reading, has the form ``F(i) = T b(i / i_K)`` (Eq I1 below):
``b`` the shear law's bracket (``model.traction.shear_bracket``), and two lumped soil quantities,

- the traction capacity ``T = n (B L_t c + W_s tan phi) / sin(phi_1)`` [N] (Eq 31; Eq 29 without
  the 1/sin phi_1), and
- the shear slip scale ``i_K = K_w / L_t`` [-], the slip at which the shear displacement at the
  rear of the traction length equals K_w.

k_p and m_m enter only through the sinkage z0 (Eq 2), which sets L_t and phi_1; c and phi only
through T; K_w only through i_K. Without a sinkage sensor, (slip, force) data therefore determine at
most T and i_K: the Jacobian of F with respect to (k_p, m_m, c, phi, K_w) has rank 2
(:func:`soil_jacobian`, ``docs/identification.md``). The fit (:func:`fit_traction`) estimates
(log T, log i_K) by bounded least squares (scipy.optimize.least_squares with the analytic Jacobian
of the weighted residuals: the bounded 'trf' from a cold start; from a warm start MINPACK's 'lm',
or the minimum on a bound, or 'trf', where 'lm' ends outside the bounds) weighted by the effective
variance of each window (the measured slip is noisy: errors in variables); its 95 %
intervals come from the Jacobian covariance, inflated for the windows' autocorrelation by the effective
sample size ``n_eff = n (1 - rho1) / (1 + rho1)`` (rho1: lag-1 autocorrelation of the residuals in
time order), with Student's t on ``n_eff - 2`` degrees of freedom.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np
from numpy.typing import ArrayLike
from scipy.special import stdtrit

from model.errors import ParameterError
from model.parameters import TerrainProperties
from model.predict import Contact, contact_geometry, predict, variability_pct
from model.reading import PRIMARY, Reading
from model.traction import shear_bracket

#: the identified lumped quantities: name -> unit
IDENTIFIED = {"traction_capacity_n": "N", "shear_slip_scale": "1"}
#: soil parameters that (slip, force) data cannot determine separately (only through T and i_K)
NOT_IDENTIFIABLE = ("k_p", "m_m", "c", "phi", "K_w")
METHOD = (
    "scipy.optimize.least_squares (analytic Jacobian; trf with bounds from a cold start, Levenberg-Marquardt "
    "from a warm start where its minimum is inside the bounds) of F = T b(i/i_K) on (log T, log i_K), "
    "weighted by the "
    "effective variance sigma_F^2 + (dF/di sigma_i)^2 (errors in slip); 95 % CI from the Jacobian "
    "covariance inflated by the effective sample size n(1-rho1)/(1+rho1), Student t; T's combined in "
    "quadrature with the force calibration's systematic uncertainty"
)
#: significant digits of the identified (and surveyed) values and intervals in the JSON: four orders
#: finer than the narrowest 95 % interval (a few per cent), and coarse enough that a fit's last bits,
#: which differ between CPUs (numpy's AVX-512 kernels round otherwise than its AVX2 ones: about
#: 1e-15 relative), do not reach the summary
REPORTED_DIGITS = 6
#: bounds of the fit: T [N], i_K [-]
CAPACITY_BOUNDS_N = (1.0, 1e7)
SLIP_SCALE_BOUNDS = (1e-4, 10.0)
#: fewest windows a fit is made from
MIN_WINDOWS = 20
#: a fit whose parameter covariance has a condition number above this is not identifiable
MAX_CONDITION = 1e10
#: a quantity whose 95 % interval spans more than this factor on either side of its value, or whose
#: value sits on a bound of the fit, is set by the bound or the prior, not the data: not identified
MAX_CI_FACTOR = 10.0
_SOIL_STEP = 1e-4  # relative step of the numerical Jacobian in the soil parameters
#: sigma_F is at least this share of the mean |F| (the torque chain's zero drift, docs/logger.md: 0.7 %)
FORCE_SD_FLOOR = 0.01
_SIGMA_ITERATIONS = 2  # fixed-point iterations of the force noise in the effective variance


def traction_model(slip: ArrayLike, capacity_n: ArrayLike, slip_scale: ArrayLike, law: str = "wong_peaked"):
    """Vehicle tractive force F = T b(i / i_K), Eq I1 (P2 Eq 31 regrouped).

    Vectorised by broadcasting.

    Parameters
    ----------
    slip : array_like
        Slip i [-] (a fraction; F is odd in i).
    capacity_n : array_like
        Traction capacity T [N].
    slip_scale : array_like
        Shear slip scale i_K = K_w / L_t [-].
    law : {'wong_peaked', 'janosi'}, default 'wong_peaked'
        The shear law of ``b`` (``model.traction.SHEAR_LAWS``).

    Returns
    -------
    numpy.ndarray
        Tractive force F [N].
    """
    i = np.asarray(slip, dtype=float)
    return np.sign(i) * np.asarray(capacity_n) * shear_bracket(np.abs(i) / np.asarray(slip_scale), law)


def _bracket_slope(u: np.ndarray, law: str) -> np.ndarray:
    """db/dU of the shear law's bracket (series below U = 1e-3)."""
    us = np.maximum(u, 1e-3)
    if law == "janosi":
        full = (-np.expm1(-us) - np.exp(-us) * us) / us**2
        series = 0.5 - u / 3.0 + u**2 / 8.0
    else:
        full = np.e * np.exp(-us) - shear_bracket(us, law) / us
        series = np.e * (0.5 - 2.0 * u / 3.0 + 3.0 * u**2 / 8.0)
    return np.where(u < 1e-3, series, full)


def _bracket_curvature(u: np.ndarray, slope: np.ndarray, law: str) -> np.ndarray:
    """d2b/dU2 of the shear law's bracket from its slope ``slope`` = db/dU (series below U = 1e-3).

    Peaked: b = (e/U)[1 - (1 + U) e^-U], b' = e e^-U - b/U, so b'' = -e e^-U - (2 b' - e e^-U)/U.
    Janosi: b = 1 - (1 - e^-U)/U, b' = (1 - e^-U)/U^2 - e^-U/U, so b'' = (e^-U - 2 b')/U.
    """
    us = np.maximum(u, 1e-3)
    if law == "janosi":
        full = (np.exp(-us) - 2.0 * slope) / us
        series = -1.0 / 3.0 + u / 4.0
    else:
        peak = np.e * np.exp(-us)
        full = -peak - (2.0 * slope - peak) / us
        series = np.e * (-2.0 / 3.0 + 3.0 * u / 4.0)
    return np.where(u < 1e-3, series, full)


def traction_slope(slip: ArrayLike, capacity_n: ArrayLike, slip_scale: ArrayLike, law: str = "wong_peaked"):
    """Slope dF/di of Eq I1: T b'(|i| / i_K) / i_K.

    Parameters
    ----------
    slip : array_like
        Slip i [-] (a fraction; F is odd in i).
    capacity_n : array_like
        Traction capacity T [N].
    slip_scale : array_like
        Shear slip scale i_K = K_w / L_t [-].
    law : {'wong_peaked', 'janosi'}, default 'wong_peaked'
        The shear law of ``b`` (``model.traction.SHEAR_LAWS``).

    Returns
    -------
    numpy.ndarray
        Slope dF/di [N].
    """
    u = np.abs(np.asarray(slip, dtype=float)) / np.asarray(slip_scale)
    return np.asarray(capacity_n) * _bracket_slope(u, law) / np.asarray(slip_scale)


def lumped_soil(
    terrain: TerrainProperties, contact: Contact, reading: Reading = PRIMARY
) -> tuple[np.ndarray, np.ndarray]:
    """T and i_K of Eq I1 for ``terrain`` (arrays broadcast) under ``contact`` and ``reading``.

    i_K = K_w / L_t with the model's traction length; T = F(i) / b(i / i_K) at i = 0.5 (any i gives
    the same T, since L_t and phi_1 do not depend on slip).

    Parameters
    ----------
    terrain : TerrainProperties
        Peat properties at one or more points.
    contact : Contact
        Geometry of one contact patch.
    reading : Reading, default PRIMARY
        Reading of the papers' model.

    Returns
    -------
    capacity : numpy.ndarray
        Traction capacity T [N].
    slip_scale : numpy.ndarray
        Shear slip scale i_K [-].
    """
    pred = predict(0.5, terrain, contact, reading)
    slip_scale = np.asarray(terrain.K_w, dtype=float) / pred.traction_length_m
    capacity = pred.tractive_force_n / shear_bracket(0.5 / slip_scale, reading.shear)
    return capacity, slip_scale


def lumped_soil_for_tyre(
    terrain: TerrainProperties, load_n: float, deflection_m: float, width_m: float
) -> tuple[float, float]:
    """T and i_K of Eq I1 for a scalar ``terrain`` and a tyre deflection (primary reading).

    Parameters
    ----------
    terrain : TerrainProperties
        Peat properties at one point (scalars).
    load_n : float
        Vehicle load W [N].
    deflection_m : float
        Tyre deflection delta [m].
    width_m : float
        Contact width B [m].

    Returns
    -------
    capacity : float
        Traction capacity T [N].
    slip_scale : float
        Shear slip scale i_K [-].
    """
    capacity, scale = lumped_soil(terrain, contact_geometry(load_n, deflection_m, width_m))
    return float(capacity), float(scale)


def soil_jacobian(
    slip: ArrayLike, terrain: TerrainProperties, contact: Contact, reading: Reading = PRIMARY
) -> tuple[np.ndarray, np.ndarray]:
    """Jacobian d ln F / d ln theta for theta = (k_p, m_m, c, phi, K_w) of a scalar ``terrain``.

    Central differences with a relative step of 1e-4.

    Parameters
    ----------
    slip : array_like
        Slips i (1-D) [-].
    terrain : TerrainProperties
        Peat properties at one point (scalars).
    contact : Contact
        Geometry of one contact patch.
    reading : Reading, default PRIMARY
        Reading of the papers' model.

    Returns
    -------
    jacobian : numpy.ndarray
        The (n_slip, 5) Jacobian [-].
    singular_values : numpy.ndarray
        Its singular values (descending): their number above ~1e-6 of the largest is the
        identifiable rank.
    """
    i = np.atleast_1d(np.asarray(slip, dtype=float))
    base = {f.name: float(getattr(terrain, f.name)) for f in fields(TerrainProperties)}
    columns = []
    for name in NOT_IDENTIFIABLE:
        up = TerrainProperties(**{**base, name: base[name] * (1 + _SOIL_STEP)})
        down = TerrainProperties(**{**base, name: base[name] * (1 - _SOIL_STEP)})
        f_up = predict(i, up, contact, reading).tractive_force_n
        f_down = predict(i, down, contact, reading).tractive_force_n
        columns.append((np.log(f_up) - np.log(f_down)) / (np.log1p(_SOIL_STEP) - np.log1p(-_SOIL_STEP)))
    jac = np.stack(columns, axis=1)
    return jac, np.linalg.svd(jac, compute_uv=False)


@dataclass(frozen=True)
class TractionFit:
    """Result of :func:`fit_traction`.

    Parameters
    ----------
    identified : bool
        False when there were too few windows or the fit was singular (then the values are NaN,
        never reported as numbers).
    values : dict of str to float
        T [N] and i_K [-], keyed as in ``IDENTIFIED``.
    ci95 : dict of str to tuple of float
        (lo, hi) of the 95 % interval per quantity.
    windows_used : int
        Windows in the fit.
    n_eff : float
        Effective sample size.
    rms_n : float
        Residual RMS [N].
    variability_pct : float
        The papers' variability of the fitted curve over the windows used [%].
    sigma_f_n : float
        The force noise sigma_F of the effective variance [N].
    """

    identified: bool
    values: dict[str, float]
    ci95: dict[str, tuple[float, float]]
    windows_used: int
    n_eff: float
    rms_n: float
    variability_pct: float
    sigma_f_n: float

    def as_dict(self) -> dict:
        """The ``identified`` JSON.

        Returns
        -------
        dict
            ``parameters`` (value, unit, ci95 of each identified quantity, to
            :data:`REPORTED_DIGITS` significant digits), ``not_identifiable``, ``windows_used`` and
            ``method``.
        """
        params = {}
        if self.identified:
            params = {
                name: {
                    "value": reported(self.values[name]),
                    "unit": unit,
                    "ci95": [reported(bound) for bound in self.ci95[name]],
                }
                for name, unit in IDENTIFIED.items()
            }
        missing = [*NOT_IDENTIFIABLE, *([] if self.identified else IDENTIFIED)]
        return {
            "parameters": params,
            "not_identifiable": missing,
            "windows_used": self.windows_used,
            "method": METHOD,
        }


def reported(x: float) -> float:
    """``x`` as the JSON reports an identified or surveyed quantity: to :data:`REPORTED_DIGITS`
    significant digits (a non-finite value as it is).

    Parameters
    ----------
    x : float
        The value.

    Returns
    -------
    float
        The value reported.
    """
    return float(f"{x:.{REPORTED_DIGITS - 1}e}") if np.isfinite(x) else float(x)


def _not_identified(n: int) -> TractionFit:
    nan = float("nan")
    return TractionFit(
        False, dict.fromkeys(IDENTIFIED, nan), dict.fromkeys(IDENTIFIED, (nan, nan)), n, nan, nan, nan, nan
    )


def lag1_autocorrelation(x: ArrayLike) -> float:
    """Lag-1 sample autocorrelation of the centred series.

    rho1 = sum(e_k e_k+1) / sum(e_k^2).

    Parameters
    ----------
    x : array_like
        The series (1-D).

    Returns
    -------
    float
        rho1 [-]; 0 for a constant series or one of fewer than two values.
    """
    e = np.asarray(x, dtype=float)
    e = e - e.mean()
    denom = float(np.dot(e, e))
    return float(np.dot(e[:-1], e[1:]) / denom) if denom > 0 and e.size > 1 else 0.0


def _bracket_terms(u: np.ndarray, law: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """b, db/dU and d2b/dU2 of the shear law's bracket at ``u`` > 0, from one exponential (the
    formulas of ``model.traction``, :func:`_bracket_slope` and :func:`_bracket_curvature`)."""
    us = np.maximum(u, 1e-3)
    em = np.expm1(-us)
    ex = em + 1.0
    if law == "janosi":
        b = 1.0 + em / us
        b1 = (-em - ex * us) / us**2
        b2 = (ex - 2.0 * b1) / us
    else:
        peak = np.e * ex
        b = np.e / us * (-em - us * ex)
        b1 = peak - b / us
        b2 = -peak - (2.0 * b1 - peak) / us
    if np.any(u < 1e-3):
        small = u < 1e-3
        b = np.where(small, shear_bracket(u, law), b)
        b1 = np.where(small, _bracket_slope(u, law), b1)
        b2 = np.where(small, _bracket_curvature(u, b1, law), b2)
    return b, b1, b2


class _WeightedResiduals:
    """The fit's residuals r = (F(i) - f) / s, s^2 = sigma_F^2 + (dF/di sigma_i)^2, at p = (log T,
    log i_K), and their Jacobian; the bracket's terms of the last p are kept for the Jacobian there.

    With u = i / i_K, F = T b(u), G = dF/di = T b'(u) / i_K: dF/dlogT = F, dF/dlogi_K = -T u b'(u);
    dG/dlogT = G, dG/dlogi_K = -G - T u b''(u) / i_K; and, the weights' dependence on p included,
    dr/dp = (dF/dp) / s - (F - f) sigma_i^2 G (dG/dp) / s^3. Slips are positive (the fit's range).
    """

    def __init__(self, slip: np.ndarray, force_n: np.ndarray, law: str, sigma_f: float, slip_sd: float):
        self.slip, self.force, self.law = slip, force_n, law
        self.sigma_f, self.slip_sd = sigma_f, slip_sd
        self._key: tuple | None = None

    def _terms(self, p: np.ndarray) -> tuple:
        key = (float(p[0]), float(p[1]), self.sigma_f)
        if key != self._key:
            capacity, scale = np.exp(p)
            u = self.slip / scale
            b, b1, b2 = _bracket_terms(u, self.law)
            model = capacity * b
            slope = capacity * b1 / scale
            s2 = self.sigma_f**2 + (slope * self.slip_sd) ** 2
            self._cache = (capacity, scale, u, b1, b2, model, slope, s2, np.sqrt(s2))
            self._key = key
        return self._cache

    def __call__(self, p: np.ndarray) -> np.ndarray:
        *_, model, _, _, s = self._terms(p)
        return (model - self.force) / s

    def jacobian(self, p: np.ndarray) -> np.ndarray:
        capacity, scale, u, b1, b2, model, slope, s2, s = self._terms(p)
        weight = (model - self.force) * self.slip_sd**2 * slope / (s2 * s)
        jac = np.empty((u.size, 2))
        jac[:, 0] = model / s - weight * slope
        jac[:, 1] = -capacity * u * b1 / s + weight * (slope + capacity * u * b2 / scale)
        return jac


def weighted_residual(
    slip: np.ndarray, force_n: np.ndarray, p: np.ndarray, law: str, sigma_f: float, slip_sd: float
) -> np.ndarray:
    """The fit's residuals (F(i) - f) / sqrt(sigma_F^2 + (dF/di sigma_i)^2) at p = (log T, log i_K).

    Parameters
    ----------
    slip : numpy.ndarray
        Slips i of the windows [-], positive (the fit's range).
    force_n : numpy.ndarray
        Measured forces f [N].
    p : numpy.ndarray
        Parameters (log T, log i_K).
    law : {'wong_peaked', 'janosi'}
        The shear law of ``b``.
    sigma_f : float
        Force noise sigma_F [N].
    slip_sd : float
        Standard deviation sigma_i of the measured slip [-].

    Returns
    -------
    numpy.ndarray
        Weighted residuals r [-].
    """
    return _WeightedResiduals(slip, force_n, law, sigma_f, slip_sd)(np.asarray(p, dtype=float))


def weighted_residual_jacobian(
    slip: np.ndarray, force_n: np.ndarray, p: np.ndarray, law: str, sigma_f: float, slip_sd: float
) -> np.ndarray:
    """Jacobian d r / d(log T, log i_K) of :func:`weighted_residual`, the weights' dependence included.

    Formulas: :class:`_WeightedResiduals`.

    Parameters
    ----------
    slip : numpy.ndarray
        Slips i of the windows [-], positive (the fit's range).
    force_n : numpy.ndarray
        Measured forces f [N].
    p : numpy.ndarray
        Parameters (log T, log i_K).
    law : {'wong_peaked', 'janosi'}
        The shear law of ``b``.
    sigma_f : float
        Force noise sigma_F [N].
    slip_sd : float
        Standard deviation sigma_i of the measured slip [-].

    Returns
    -------
    numpy.ndarray
        The (n, 2) Jacobian.
    """
    return _WeightedResiduals(slip, force_n, law, sigma_f, slip_sd).jacobian(np.asarray(p, dtype=float))


def fit_traction(
    slip: ArrayLike,
    force_n: ArrayLike,
    law: str = "wong_peaked",
    start: tuple[float, float] | None = None,
    slip_sd: float = 0.0,
    force_systematic: float = 0.0,
    sigma_f: float | None = None,
) -> TractionFit:
    """Fit Eq I1 to windows in time order.

    The residuals are weighted by the effective variance ``sigma_F^2 + (dF/di sigma_i)^2``
    (Deming's errors-in-variables weighting; without it a noisy slip flattens the fitted curve),
    with ``sigma_F`` estimated from the residuals by fixed-point iteration (at least
    ``FORCE_SD_FLOOR`` of the mean force, so that windows at the curve's peak do not take all the
    weight). Non-finite pairs are dropped. Deterministic for the same input.

    Parameters
    ----------
    slip : array_like
        Slips i of the windows, in (0, 1) [-].
    force_n : array_like
        Measured tractive forces f [N], of the shape of ``slip``.
    law : {'wong_peaked', 'janosi'}, default 'wong_peaked'
        The shear law of ``b``.
    start : tuple of float, optional
        (T [N], i_K [-]) to warm-start from (default: T = 2 max|F|, i_K = 0.1).
    slip_sd : float, default 0.0
        The standard deviation of the measured slip [-] (the instruments' random error).
    force_systematic : float, default 0.0
        The relative standard uncertainty of the force's calibration (zero and scale), which scales
        T one for one; it is combined with the statistical one in quadrature (GUM type B) in T's
        interval.
    sigma_f : float, optional
        sigma_F [N] to use as it is (a warm start: no fixed-point iterations).

    Returns
    -------
    TractionFit
        The fit; ``identified`` False when it is not identifiable.

    Raises
    ------
    ParameterError
        If the shapes of ``slip`` and ``force_n`` differ.
    """
    from scipy.optimize import OptimizeResult, least_squares  # imported when a fit is made: slow to import

    i = np.asarray(slip, dtype=float)
    f = np.asarray(force_n, dtype=float)
    if i.shape != f.shape:
        raise ParameterError(f"force_n: shape {f.shape} does not match slip {i.shape}")
    ok = np.isfinite(i) & np.isfinite(f) & (i > 0) & (i < 1)
    i, f = i[ok], f[ok]
    n = i.size
    if n < MIN_WINDOWS:
        return _not_identified(n)
    lo = np.log([CAPACITY_BOUNDS_N[0], SLIP_SCALE_BOUNDS[0]])
    hi = np.log([CAPACITY_BOUNDS_N[1], SLIP_SCALE_BOUNDS[1]])
    x0 = np.log(start) if start is not None else np.log([max(2.0 * float(np.abs(f).max()), 10.0), 0.1])
    x = np.clip(x0, lo + 1e-9, hi - 1e-9)

    floor = FORCE_SD_FLOOR * float(np.mean(np.abs(f))) + 1e-9
    iterations = _SIGMA_ITERATIONS if sigma_f is None else 0
    sigma_f = max(float(np.std(f)), floor) if sigma_f is None else sigma_f

    def slope_term(p: np.ndarray) -> np.ndarray:
        """(dF/di sigma_i)^2 [N^2] at the measured slips."""
        return (traction_slope(i, *np.exp(p), law) * slip_sd) ** 2

    residual = _WeightedResiduals(i, f, law, sigma_f, slip_sd)
    jacobian = residual.jacobian

    def solve(x: np.ndarray):
        """The least-squares minimum from ``x``: from a cold start, the bounded 'trf'; from a warm
        start, MINPACK's Levenberg-Marquardt (little overhead per iteration) when it converges inside
        the bounds; when it leaves them, the minimum on the bound it crossed (Levenberg-Marquardt in
        the other parameter, kept if the cost's gradient there points out of the bounds: a
        constrained minimum); else the bounded 'trf' from ``x``."""
        if start is None:  # a cold start may be far off: the bounded, more conservative 'trf'
            return least_squares(residual, x, jac=jacobian, bounds=(lo, hi), method="trf")
        result = least_squares(residual, x, jac=jacobian, method="lm")
        if result.status > 0 and np.all(result.x > lo) and np.all(result.x < hi):
            return result
        on_bound = _on_bound(result)
        return (
            on_bound
            if on_bound is not None
            else least_squares(residual, x, jac=jacobian, bounds=(lo, hi), method="trf")
        )

    def _on_bound(unbounded):
        """The minimum with one parameter that ``unbounded`` took out of the bounds held at that
        bound (the slip scale's tried first), or None."""
        if unbounded.status <= 0 or not np.all(np.isfinite(unbounded.x)):
            return None
        for fixed in (1, 0):
            edge = lo[fixed] if unbounded.x[fixed] <= lo[fixed] else hi[fixed]
            if lo[fixed] < unbounded.x[fixed] < hi[fixed]:
                continue
            free = 1 - fixed

            def point(q: np.ndarray, fixed=fixed, free=free, edge=edge) -> np.ndarray:
                p = np.empty(2)
                p[fixed], p[free] = edge, q[0]
                return p

            partial = least_squares(
                lambda q, point=point: residual(point(q)),
                np.clip(x[free : free + 1], lo[free] + 1e-9, hi[free] - 1e-9),
                jac=lambda q, point=point, free=free: jacobian(point(q))[:, free : free + 1],
                method="lm",
            )
            p = point(partial.x)
            if partial.status <= 0 or not lo[free] < p[free] < hi[free]:
                continue
            fun, jac = residual(p), jacobian(p)
            gradient = jac[:, fixed] @ fun  # d cost / d p[fixed]: outward is < 0 at the upper bound
            if (gradient <= 0) if edge == hi[fixed] else (gradient >= 0):
                return OptimizeResult(x=p, fun=fun, jac=jac, status=partial.status)
        return None

    with np.errstate(over="ignore", divide="ignore", invalid="ignore"):  # lm may try far-off points
        for _ in range(iterations):
            x = solve(x).x
            raw = traction_model(i, *np.exp(x), law) - f
            sigma_f = float(np.sqrt(max(float(np.mean(raw**2) - np.mean(slope_term(x))), floor**2)))
            residual.sigma_f = sigma_f
        result = solve(x)
    jac, res = result.jac, result.fun
    jtj = jac.T @ jac
    if not np.all(np.isfinite(jtj)) or np.linalg.cond(jtj) > MAX_CONDITION:
        return _not_identified(n)
    rho = min(max(lag1_autocorrelation(res), 0.0), 0.99)
    n_eff = max(n * (1.0 - rho) / (1.0 + rho), 3.0)
    s2 = float(res @ res) / (n - 2)
    cov = np.linalg.inv(jtj) * s2 * n / n_eff
    half = stdtrit(n_eff - 2.0, 0.975) * np.sqrt(np.diag(cov))
    half[0] = float(np.hypot(half[0], 1.96 * force_systematic))
    on_bound = (result.x <= lo + 1e-6) | (result.x >= hi - 1e-6)
    if np.any(on_bound) or np.any(half > np.log(MAX_CI_FACTOR)):
        return _not_identified(n)
    names = tuple(IDENTIFIED)
    values = {name: float(np.exp(result.x[k])) for k, name in enumerate(names)}
    lo_ci, hi_ci = np.exp(np.minimum(result.x - half, 700.0)), np.exp(np.minimum(result.x + half, 700.0))
    ci = {name: (float(lo_ci[k]), float(hi_ci[k])) for k, name in enumerate(names)}
    fitted = traction_model(i, *np.exp(result.x), law)
    rms = float(np.sqrt(np.mean((fitted - f) ** 2)))
    return TractionFit(True, values, ci, n, n_eff, rms, variability_pct(f, fitted), sigma_f)
