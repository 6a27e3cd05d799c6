"""The tyre model: Eq 11 contact length, monotonic response to inflation and load, vectorisation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from model.errors import ParameterError
from model.parameters import tyre
from model.tyre import contact_length, tyre_contact, tyre_law


def test_contact_length_eq11_by_hand() -> None:
    # 2 sqrt(0.03 (1.2138 - 0.03)) = 2 sqrt(0.035514) = 0.376903
    assert contact_length(0.03, 1.2138) == pytest.approx(0.376903, abs=1e-6)
    assert contact_length(0.0, 1.2138) == 0.0


def test_deflection_law_by_hand() -> None:
    # 6.5 kN on a 16.9-24 at 140 kPa nominal + 25 kPa carcass: pi sqrt(1.2138 * 0.429) = 2.26696 m
    c = tyre_contact(0.0, 6500.0)
    assert c.deflection_m == pytest.approx(6500.0 / (2.26696 * 165e3), rel=1e-4)
    assert c.rolling_radius_m == pytest.approx(1.2138 / 2 - c.deflection_m / 3)
    assert c.contact_length_m == pytest.approx(2 * math.sqrt(c.deflection_m * (1.2138 - c.deflection_m)))


def test_monotonic_in_inflation_reduction() -> None:
    c = tyre_contact(np.array([0.0, 0.05, 0.10, 0.15, 0.3]), 6500.0)
    for field in (c.deflection_m, c.width_m, c.contact_length_m):
        assert np.all(np.diff(field) > 0)
    assert np.all(np.diff(c.rolling_radius_m) < 0)


def test_monotonic_in_load_and_broadcast() -> None:
    c = tyre_contact(np.array([[0.0], [0.15]]), np.array([6500.0, 8625.0]))
    assert np.shape(c.deflection_m) == (2, 2)
    assert np.all(np.diff(c.deflection_m, axis=1) > 0)
    assert np.all(np.diff(c.deflection_m, axis=0) > 0)


def test_fifteen_percent_is_far_from_the_papers_forty_and_thirty_five() -> None:
    full, low = tyre_contact(0.0, 6500.0), tyre_contact(0.15, 6500.0)
    assert 1.03 < low.contact_length_m / full.contact_length_m < 1.12
    assert 1.0 < low.width_m / full.width_m < 1.01


def test_width_starts_at_the_section_width() -> None:
    c = tyre_contact(0.0, 1.0)  # 1 N: no deflection to speak of
    assert c.width_m == pytest.approx(tyre().width_m, rel=1e-5)
    assert tyre_law().nominal_inflation_pa == 140e3


@pytest.mark.parametrize(
    ("reduction", "load", "message"),
    [
        (0.5, 6500.0, "inflation_reduction must be in [0, 0.5), got 0.5"),
        (-0.1, 6500.0, "inflation_reduction must be in [0, 0.5), got -0.1"),
        (0.1, 0.0, "load_per_tyre_n must be > 0 N, got 0.0"),
        (0.1, 2e6, "beyond its section height"),
    ],
)
def test_errors(reduction: float, load: float, message: str) -> None:
    with pytest.raises(ParameterError) as err:
        tyre_contact(reduction, load)
    assert message in str(err.value)
