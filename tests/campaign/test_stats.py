"""The campaign's statistics against data whose truth is known (normal samples, simulation)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats as scipy_stats

from daq.campaign.stats import pooled_sd, power, runs_needed, t_interval


def test_t_interval_covers_the_true_mean_95_percent_of_the_time() -> None:
    rng = np.random.default_rng(14)
    trials, n, mu = 4000, 6, 10.0
    hits = 0
    for _ in range(trials):
        ci = t_interval(rng.normal(mu, 0.7, n))
        hits += ci.low <= mu <= ci.high
    # 95 % nominal; a binomial 4000-trial estimate lies within ±1.5 % with > 99.8 % probability
    assert abs(hits / trials - 0.95) < 0.015


def test_t_interval_of_one_or_no_value_has_no_width() -> None:
    one = t_interval([3.0, float("nan")])
    assert one.n == 1 and one.mean == 3.0 and np.isnan(one.low) and np.isnan(one.high)
    assert t_interval([]).n == 0


def test_pooled_sd_matches_the_textbook_formula() -> None:
    a, b = [1.0, 2.0, 4.0], [3.0, 7.0]
    expected = np.sqrt((2 * np.var(a, ddof=1) + 1 * np.var(b, ddof=1)) / 3)
    assert pooled_sd(a, b) == pytest.approx(expected)


def test_power_agrees_with_the_normal_approximation_for_large_n() -> None:
    # for large n the t-test is a z-test: power ~ Phi(d sqrt(n/2) - z_0.975)
    n, d = 400, 0.2
    z = scipy_stats.norm.cdf(d * np.sqrt(n / 2) - scipy_stats.norm.ppf(0.975))
    assert float(power(n, d, 1.0)) == pytest.approx(z, abs=0.005)


@pytest.mark.parametrize(("difference", "sd"), [(1.55, 0.9), (0.65, 0.5), (1.0, 1.0)])
def test_runs_needed_gives_80_percent_power_by_simulation(difference: float, sd: float) -> None:
    n = runs_needed(difference, sd)
    assert n is not None and float(power(n, difference, sd)) >= 0.8 > float(power(n - 1, difference, sd))
    rng = np.random.default_rng(int(1000 * difference))
    trials = 4000
    a = rng.normal(difference, sd, (trials, n))
    b = rng.normal(0.0, sd, (trials, n))
    rejected = scipy_stats.ttest_ind(a, b, axis=1).pvalue < 0.05
    # the simulated power at n agrees with the noncentral-t power (binomial sd <= 0.8 %)
    assert rejected.mean() == pytest.approx(float(power(n, difference, sd)), abs=0.025)
    a, b = a[:, : n - 1], b[:, : n - 1]
    if n - 1 >= 2:
        assert (scipy_stats.ttest_ind(a, b, axis=1).pvalue < 0.05).mean() < 0.8


def test_runs_needed_has_no_answer_without_a_difference_or_scatter() -> None:
    assert runs_needed(0.0, 1.0) is None
    assert runs_needed(1.0, float("nan")) is None
    assert runs_needed(1.0, 0.0) == 2
