"""round_half_even and is_finite give what round and math.isfinite give."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from model.native_math import is_finite, round_half_even


@given(st.floats(allow_nan=False, allow_infinity=False))
def test_round_half_even_is_round_for_any_finite_float(x: float) -> None:
    assert round_half_even(x) == round(x)


@given(st.integers(-(2**60), 2**60), st.sampled_from([-0.5, 0.5, -1e-17, 1e-17]))
def test_round_half_even_is_round_at_and_near_halves(k: int, offset: float) -> None:
    x = k / 2 + offset  # halves, and the floats nearest to them
    assert round_half_even(x) == round(x)


@pytest.mark.parametrize(
    "x",
    [0.49999999999999994, -0.49999999999999994, 0.5, -0.5, 1.5, 2.5, -2.5, 2.0**52 + 1, -(2.0**53), 1e300],
)
def test_round_half_even_is_round_at_the_edges(x: float) -> None:
    assert round_half_even(x) == round(x)


@pytest.mark.parametrize(
    "x, error", [(math.inf, OverflowError), (-math.inf, OverflowError), (math.nan, ValueError)]
)
def test_round_half_even_refuses_what_round_refuses(x: float, error: type[Exception]) -> None:
    with pytest.raises(error):
        round(x)
    with pytest.raises(error):
        round_half_even(x)


@given(st.floats())
def test_is_finite_is_math_isfinite(x: float) -> None:
    assert is_finite(x) is math.isfinite(x)
