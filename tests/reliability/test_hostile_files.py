"""R5: hostile TOML at every loader of a user's file ends in one ParameterError line, never a traceback.

Hypothesis mutates the shipped files (a value replaced by a hostile one, a key dropped or added,
a table replaced) and writes them with tomli_w; each loader must either load the file or raise
:class:`ParameterError` whose message is one line naming the file. Files that are not regular
(FIFO, a symlink to /dev/zero), too large or nested too deeply are refused before or while parsing.
"""

from __future__ import annotations

import datetime as dt
import math
from typing import Any

import numpy as np
import pytest
import tomli_w
from file_harness import LOADERS, MUST_REFUSE, SPECIAL, key_paths, mutated_files, outcome, with_value
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

HOSTILE = st.one_of(
    st.sampled_from(
        [math.inf, -math.inf, math.nan, 1e300, -1e300, 1e-300, -1e-300, 0, 0.0, -1, 2**63, 2**64]
    ),
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-(2**70), max_value=2**70),
    st.booleans(),
    st.text(max_size=12),
    st.datetimes(min_value=dt.datetime(1, 1, 1), max_value=dt.datetime(9999, 12, 31)),
    st.recursive(st.integers(-3, 3), lambda inner: st.lists(inner, max_size=3), max_leaves=6),
    st.dictionaries(st.text("abc_", min_size=1, max_size=4), st.integers(-3, 3), max_size=2),
)


def _mutated(table: dict[str, Any], path: tuple, action: str, value: Any) -> dict[str, Any]:
    if action == "add":
        return with_value(table, (*path[:-1], f"{path[-1]}_unknown"), value)
    return with_value(table, path, value if action == "replace" else None)


@st.composite
def hostile_files(draw: st.DrawFn, base: dict[str, Any]) -> dict[str, Any]:
    """``base`` with one to three mutations."""
    table = base
    for _ in range(draw(st.integers(1, 3))):
        paths = key_paths(table)
        if not paths:
            break
        table = _mutated(
            table,
            draw(st.sampled_from(paths)),
            draw(st.sampled_from(["replace", "drop", "add"])),
            draw(HOSTILE),
        )
    return table


def _load(kind: str, path) -> None:
    result, message = outcome(kind, path)
    assert result in ("refused", "loaded"), f"{result}: {message}"


@pytest.mark.parametrize("kind", LOADERS)
@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_hostile_toml_is_loaded_or_one_parameter_error(tmp_path, kind, data):
    table = data.draw(hostile_files(LOADERS[kind][1]))
    path = tmp_path / f"{kind}.toml"
    path.write_text(tomli_w.dumps(table), encoding="utf-8")
    _load(kind, path)


@pytest.mark.parametrize("kind", LOADERS)
@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(content=st.binary(max_size=200) | st.text(max_size=200).map(str.encode))
def test_arbitrary_bytes_are_loaded_or_one_parameter_error(tmp_path, kind, content):
    path = tmp_path / f"{kind}.toml"
    path.write_bytes(content)
    _load(kind, path)


def _role(kind: str) -> str:
    return {
        "scenario": "scenario file",
        "calibration": "calibration file",
        "k3gn": "k3gn config",
        "instruments": "instrument config",
    }[kind]


@pytest.mark.parametrize("kind", LOADERS)
@pytest.mark.parametrize("case", SPECIAL)
def test_special_files_are_refused_without_reading_them_whole(tmp_path, kind, case):
    make, reason = SPECIAL[case]
    path = make(tmp_path)
    assert outcome(kind, path) == ("refused", f"{_role(kind)} {str(path)!r}: {reason}")


def test_every_class_of_the_campaign_is_refused_where_it_must_be(tmp_path):
    """The campaign's cases (a small seeded draw): no failure, and the must-refuse classes refused."""
    for i, (kind, name, table) in enumerate(mutated_files(np.random.default_rng(2009), per_class=2)):
        path = tmp_path / f"{i}.toml"
        path.write_text(tomli_w.dumps(table), encoding="utf-8")
        result, message = outcome(kind, path)
        allowed = ("refused",) if name in MUST_REFUSE else ("refused", "loaded")
        assert result in allowed, f"{kind} {name} {table}: {result} {message}"
