"""The campaign's statistics: Student-t confidence intervals and the two-sample t-test's power.

Methods: the mean of n runs with the two-sided Student-t interval ``mean ± t(1-α/2, n-1)·s/√n``
(``s`` the sample standard deviation); the power of a two-sided two-sample t-test with n runs per
condition and a common standard deviation σ (pooled), from the noncentral t distribution:
``power = P(T > t_c) + P(T < -t_c)``, ``T ~ t'(df = 2n-2, δ = Δ/(σ·√(2/n)))``, ``t_c = t(1-α/2, df)``;
the runs needed are the smallest n whose power reaches the target.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy import stats

#: largest number of runs per condition :func:`runs_needed` looks at
MAX_RUNS = 100_000


@dataclass(frozen=True)
class Interval:
    """Mean, standard deviation and two-sided Student-t interval of ``n`` values (NaN where undefined).

    Parameters
    ----------
    n : int
        Number of values.
    mean : float
        Their mean.
    sd : float
        Their sample standard deviation.
    low : float
        Lower end of the interval.
    high : float
        Upper end of the interval.
    """

    n: int
    mean: float
    sd: float
    low: float
    high: float


def t_interval(values: Sequence[float], confidence: float = 0.95) -> Interval:
    """The Student-t interval of the mean of ``values`` (NaNs left out); needs 2 values for an interval.

    Parameters
    ----------
    values : sequence of float
        The values.
    confidence : float, optional
        Confidence level of the interval [-].

    Returns
    -------
    Interval
        Count, mean, standard deviation and interval.
    """
    x = np.asarray(values, dtype=float)
    x = x[np.isfinite(x)]
    n = int(x.size)
    if n == 0:
        return Interval(0, math.nan, math.nan, math.nan, math.nan)
    mean = float(x.mean())
    if n == 1:
        return Interval(1, mean, math.nan, math.nan, math.nan)
    sd = float(x.std(ddof=1))
    half = float(stats.t.ppf(0.5 + confidence / 2, n - 1)) * sd / math.sqrt(n)
    return Interval(n, mean, sd, mean - half, mean + half)


def pooled_sd(a: Sequence[float], b: Sequence[float]) -> float:
    """Pooled standard deviation of two samples, ``√(((n_a-1)s_a² + (n_b-1)s_b²)/(n_a+n_b-2))``.

    Parameters
    ----------
    a : sequence of float
        One sample (NaNs left out).
    b : sequence of float
        The other sample (NaNs left out).

    Returns
    -------
    float
        The pooled standard deviation, NaN if a sample has fewer than 2 values.
    """
    x, y = (np.asarray(v, dtype=float) for v in (a, b))
    x, y = x[np.isfinite(x)], y[np.isfinite(y)]
    dof = x.size + y.size - 2
    if x.size < 2 or y.size < 2:
        return math.nan
    return math.sqrt(((x.size - 1) * x.var(ddof=1) + (y.size - 1) * y.var(ddof=1)) / dof)


def power(n: int | np.ndarray, difference: float, sd: float, alpha: float = 0.05) -> np.ndarray:
    """Power of the two-sided two-sample t-test with ``n`` runs per condition (vectorised over n).

    Parameters
    ----------
    n : int or numpy.ndarray
        Runs per condition.
    difference : float
        The difference of the means to detect.
    sd : float
        The common standard deviation, in the unit of ``difference``.
    alpha : float, optional
        Significance level [-].

    Returns
    -------
    numpy.ndarray
        The power [-] for each ``n``.
    """
    n = np.asarray(n, dtype=float)
    df = 2 * n - 2
    delta = abs(difference) / (sd * np.sqrt(2 / n))
    crit = stats.t.ppf(1 - alpha / 2, df)
    return stats.nct.sf(crit, df, delta) + stats.nct.cdf(-crit, df, delta)


def runs_needed(difference: float, sd: float, alpha: float = 0.05, target: float = 0.8) -> int | None:
    """Smallest n per condition (>= 2) whose power reaches ``target``.

    Parameters
    ----------
    difference : float
        The difference of the means to detect.
    sd : float
        The common standard deviation, in the unit of ``difference``.
    alpha : float, optional
        Significance level [-].
    target : float, optional
        The power to reach [-].

    Returns
    -------
    int or None
        The runs per condition; None past MAX_RUNS or undefined.
    """
    if not (math.isfinite(difference) and math.isfinite(sd)) or difference == 0:
        return None
    if sd == 0:
        return 2
    lo, hi = 2, 2
    while float(power(hi, difference, sd, alpha)) < target:
        if hi >= MAX_RUNS:
            return None
        lo, hi = hi, min(2 * hi, MAX_RUNS)
    while lo < hi:  # power grows with n: bisect for the first n that reaches the target
        mid = (lo + hi) // 2
        if float(power(mid, difference, sd, alpha)) >= target:
            hi = mid
        else:
            lo = mid + 1
    return hi
