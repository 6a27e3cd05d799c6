"""The validation layer (model/schema.py): bounds, one-line errors naming key, value, unit and reason."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st
from pydantic import Field

from model.errors import ParameterError
from model.schema import Bound, FileModel, quantity, validate

LOAD = Bound("kN", ge=1.0, le=200.0, reason="a wheeled vehicle")
RATE = Bound("Hz", gt=0, lt=100, reason="test")


class _Inner(FileModel):
    rate_hz: float = quantity(RATE, "step rate")


class _File(FileModel):
    load_kn: float = quantity(LOAD, "vehicle weight")
    count: int = Field(ge=0)
    inner: list[_Inner] = Field(default_factory=list)


@given(st.floats(allow_nan=True, allow_infinity=True) | st.integers(-(2**70), 2**70))
def test_a_bound_refuses_exactly_the_values_outside_it(value):
    inside = math.isfinite(value) and 1.0 <= value <= 200.0
    assert (LOAD.refusal(value) is None) == inside


@given(st.floats(allow_nan=False, allow_infinity=False))
def test_open_bounds_refuse_their_ends(value):
    assert (RATE.refusal(value) is None) == (0 < value < 100)


def test_a_bool_is_not_a_number():
    assert LOAD.refusal(True) == "must be a valid number"


def test_check_names_the_value_unit_and_reason():
    with pytest.raises(
        ParameterError, match=r"^--load-kn = 1000000000.0: must be <= 200 kN \(a wheeled vehicle\)$"
    ):
        LOAD.check(1e9, "--load-kn")
    assert LOAD.check(26, "--load-kn") == 26


@pytest.mark.parametrize(
    ("data", "message"),
    [
        (
            {"load_kn": 0.5, "count": 1},
            "f.toml: load_kn = 0.5: must be >= 1 kN (vehicle weight; a wheeled vehicle)",
        ),
        (
            {"load_kn": math.inf, "count": 1},
            "f.toml: load_kn = inf: must be a finite number (vehicle weight)",
        ),
        ({"load_kn": "26", "count": 1}, "f.toml: load_kn = '26': must be a valid number (vehicle weight)"),
        ({"load_kn": 26.0, "count": 1.0}, "f.toml: count = 1.0: must be a valid integer"),
        ({"count": 1}, "f.toml: load_kn: missing (vehicle weight)"),
        ({"load_kn": 26.0, "count": 1, "x": [1]}, "f.toml: x = [1]: unknown key"),
        (
            {"load_kn": 26.0, "count": 1, "inner": [{"rate_hz": 100}]},
            "f.toml: inner[0].rate_hz = 100: must be < 100 Hz (step rate; test)",
        ),
        ([1, 2], "f.toml: [1, 2]: must be a valid dictionary"),
    ],
)
def test_validate_gives_one_line_naming_where_key_value_and_unit(data, message):
    with pytest.raises(ParameterError) as info:
        validate(_File, data, "f.toml")
    assert str(info.value) == message


def test_a_long_or_deep_value_is_shortened_in_the_message():
    deep: list = []
    for _ in range(500):
        deep = [deep]
    with pytest.raises(ParameterError) as info:
        validate(_File, {"load_kn": deep, "count": "x" * 10_000}, "f.toml")
    assert len(str(info.value)) < 200 and "\n" not in str(info.value)


def test_a_valid_table_gives_typed_values():
    f = validate(_File, {"load_kn": 26, "count": 3, "inner": [{"rate_hz": 50}]}, "f.toml")
    assert (f.load_kn, f.count, f.inner[0].rate_hz) == (26.0, 3, 50.0) and isinstance(f.load_kn, float)
