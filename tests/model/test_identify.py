"""model.identify: Eq I1 against the full model, the identifiability rank, and the fit on known data."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from model.errors import ParameterError
from model.identify import (
    IDENTIFIED,
    MIN_WINDOWS,
    NOT_IDENTIFIABLE,
    fit_traction,
    lag1_autocorrelation,
    lumped_soil,
    soil_jacobian,
    traction_model,
    traction_slope,
    weighted_residual,
    weighted_residual_jacobian,
)
from model.parameters import terrain_statistics
from model.predict import contact_geometry, predict
from model.reading import Reading
from model.terrain import TerrainProfile

CONTACT = contact_geometry(26e3, 0.03)


@pytest.mark.parametrize("reading", [Reading(), Reading(traction="eq29"), Reading(shear="janosi")])
def test_eq_i1_is_the_full_model_at_every_station_and_slip(reading):
    profile = TerrainProfile.draw("undrained", 2009)
    capacity, scale = lumped_soil(profile.stations, CONTACT, reading)
    slip = np.linspace(0.01, 0.9, 40)[:, None]
    full = predict(slip, profile.stations, CONTACT, reading).tractive_force_n
    np.testing.assert_allclose(traction_model(slip, capacity, scale, reading.shear), full, rtol=1e-12)


def test_traction_model_is_odd_in_slip():
    assert traction_model(-0.2, 1e4, 0.05) == pytest.approx(-traction_model(0.2, 1e4, 0.05))


@pytest.mark.parametrize("condition", ["undrained", "drained"])
def test_soil_jacobian_has_rank_two(condition):
    _, sv = soil_jacobian(np.linspace(0.05, 0.25, 30), terrain_statistics(condition).mean, CONTACT)
    assert sv.shape == (len(NOT_IDENTIFIABLE),)
    assert sv[1] > 1e-3 * sv[0]  # two directions are seen
    assert np.all(sv[2:] < 1e-8 * sv[0])  # the other three are not


def _ar1(n: int, rho: float, sd: float, rng: np.random.Generator) -> np.ndarray:
    e = np.empty(n)
    e[0] = rng.normal(0, sd)
    for k in range(1, n):
        e[k] = rho * e[k - 1] + rng.normal(0, sd * np.sqrt(1 - rho**2))
    return e


def test_fit_recovers_known_values_and_its_interval_covers_them_95_percent():
    """Coverage on data where the truth is known: autocorrelated noise (AR(1), rho = 0.7)."""
    rng = np.random.default_rng(11)
    truth = {"traction_capacity_n": 2.3e4, "shear_slip_scale": 0.08}
    hits = dict.fromkeys(IDENTIFIED, 0)
    errors = []
    runs = 200
    for _ in range(runs):
        slip = np.clip(0.12 + _ar1(400, 0.95, 0.04, rng), 0.02, 0.4)
        force = traction_model(slip, *truth.values()) + _ar1(400, 0.7, 400.0, rng)
        fit = fit_traction(slip, force)
        assert fit.identified and fit.windows_used == 400
        for name in IDENTIFIED:
            lo, hi = fit.ci95[name]
            hits[name] += lo <= truth[name] <= hi
        errors.append(abs(fit.values["shear_slip_scale"] / truth["shear_slip_scale"] - 1))
    for name in IDENTIFIED:
        assert 0.90 <= hits[name] / runs <= 0.99, (name, hits[name])
    assert np.median(errors) < 0.05


def test_without_the_inflation_the_interval_would_undercover():
    """The effective-sample-size inflation is what makes the coverage: the fit reports n_eff < n."""
    rng = np.random.default_rng(5)
    slip = np.clip(0.12 + _ar1(400, 0.95, 0.04, rng), 0.02, 0.4)
    force = traction_model(slip, 2.3e4, 0.08) + _ar1(400, 0.7, 400.0, rng)
    fit = fit_traction(slip, force)
    assert fit.n_eff < 0.4 * fit.windows_used


def test_too_few_windows_identify_nothing_and_give_no_number():
    slip = np.linspace(0.05, 0.2, MIN_WINDOWS - 1)
    fit = fit_traction(slip, traction_model(slip, 2e4, 0.05))
    out = fit.as_dict()
    assert not fit.identified and out["parameters"] == {}
    assert set(out["not_identifiable"]) == {*NOT_IDENTIFIABLE, *IDENTIFIED}
    assert out["windows_used"] == MIN_WINDOWS - 1 and "least_squares" in out["method"]


def test_the_json_reports_six_significant_digits_that_a_fits_last_bits_do_not_change():
    """A fit's last bits differ between CPUs (AVX-512 or not); the summary's digits do not."""
    slip = np.linspace(0.05, 0.3, 60)
    wavy = 1 + 0.01 * np.sin(slip * 40)
    fit = fit_traction(slip, traction_model(slip, 2.345678901e4, 0.0512345678) * wavy)
    assert fit.identified
    nudged = dataclasses.replace(
        fit,
        values={k: v * (1 + 4e-15) for k, v in fit.values.items()},
        ci95={k: (lo * (1 - 4e-15), hi * (1 + 4e-15)) for k, (lo, hi) in fit.ci95.items()},
    )
    out = fit.as_dict()["parameters"]
    assert nudged.as_dict()["parameters"] == out
    for name, entry in out.items():
        exact_values = [fit.values[name], *fit.ci95[name]]
        for value, exact in zip([entry["value"], *entry["ci95"]], exact_values, strict=True):
            assert value == float(f"{exact:.5e}") and value == pytest.approx(exact, rel=5e-6)


def test_non_finite_and_out_of_range_pairs_are_dropped():
    slip = np.r_[np.linspace(0.05, 0.3, 50), np.nan, 0.0, 1.5]
    force = traction_model(np.nan_to_num(slip), 2e4, 0.05)
    fit = fit_traction(slip, force)
    assert fit.windows_used == 50
    assert fit.values["traction_capacity_n"] == pytest.approx(2e4, rel=1e-6)


def test_mismatched_shapes_are_a_parameter_error():
    with pytest.raises(ParameterError, match="force_n: shape"):
        fit_traction(np.ones(30) * 0.1, np.ones(29))


def test_warm_start_converges_to_the_same_fit():
    rng = np.random.default_rng(2)
    slip = rng.uniform(0.03, 0.3, 300)
    force = traction_model(slip, 1.5e4, 0.06) + rng.normal(0, 300, 300)
    cold, warm = fit_traction(slip, force), fit_traction(slip, force, start=(1.4e4, 0.05))
    for name in IDENTIFIED:
        assert warm.values[name] == pytest.approx(cold.values[name], rel=1e-5)


def test_lag1_autocorrelation_of_known_series():
    assert lag1_autocorrelation(np.tile([1.0, -1.0], 50)) == pytest.approx(-0.99, abs=0.01)
    assert lag1_autocorrelation(np.ones(10)) == 0.0


def test_effective_variance_removes_the_flattening_by_a_noisy_slip():
    """Errors in variables, truth known: slip noise 0.25 points on slips of 2-8 %."""
    rng = np.random.default_rng(8)
    truth = 0.10
    plain, weighted = [], []
    for _ in range(40):
        true_slip = np.clip(0.05 + _ar1(300, 0.98, 0.006, rng), 0.01, 0.2)
        force = traction_model(true_slip, 2.3e4, truth) + rng.normal(0, 50, 300)
        slip = true_slip + rng.normal(0, 0.0025, 300)
        plain.append(fit_traction(slip, force).values["shear_slip_scale"] / truth - 1)
        weighted.append(fit_traction(slip, force, slip_sd=0.0025).values["shear_slip_scale"] / truth - 1)
    assert np.median(plain) < -0.10  # least squares on a noisy slip flattens the curve
    assert abs(np.median(weighted)) < 0.05


@pytest.mark.parametrize("law", ["wong_peaked", "janosi"])
def test_traction_slope_is_the_derivative_of_eq_i1(law):
    slip = np.r_[1e-6, 5e-5, np.linspace(0.001, 0.9, 50)]
    h = 1e-7
    numeric = (traction_model(slip + h, 2e4, 0.05, law) - traction_model(slip - h, 2e4, 0.05, law)) / (2 * h)
    np.testing.assert_allclose(traction_slope(slip, 2e4, 0.05, law), numeric, rtol=1e-5, atol=1e-3)


@pytest.mark.parametrize("law", ["wong_peaked", "janosi"])
@pytest.mark.parametrize("slip_sd", [0.0, 0.0025, 0.02])
def test_analytic_jacobian_of_the_weighted_residuals_is_the_finite_difference_one(law, slip_sd):
    """Central differences in (log T, log i_K), the effective variance's dependence on them included;
    slips down to U = i / i_K < 1e-3 (the brackets' series branch) and well past the peak."""
    rng = np.random.default_rng(5)
    slip = np.r_[1e-5, 4e-5, rng.uniform(0.002, 0.9, 60)]
    p = np.log([2.1e4, 0.06])
    force = traction_model(slip, *np.exp(p), law) * (1 + rng.normal(0, 0.05, slip.size))
    h = 1e-6
    numeric = np.stack(
        [
            (
                weighted_residual(slip, force, p + h * e, law, 150.0, slip_sd)
                - weighted_residual(slip, force, p - h * e, law, 150.0, slip_sd)
            )
            / (2 * h)
            for e in np.eye(2)
        ],
        axis=1,
    )
    analytic = weighted_residual_jacobian(slip, force, p, law, 150.0, slip_sd)
    np.testing.assert_allclose(analytic, numeric, rtol=1e-6, atol=1e-6 * np.abs(numeric).max())
