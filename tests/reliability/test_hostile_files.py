"""R5: hostile TOML at every loader of a user's file ends in one ParameterError line, never a traceback.

Hypothesis mutates the shipped files (a value replaced by a hostile one, a key dropped or added,
a table replaced) and writes them with tomli_w; each loader must either load the file or raise
:class:`ParameterError` whose message is one line naming the file. Files that are not regular
(FIFO, a symlink to /dev/zero), too large or nested too deeply are refused before or while parsing.
"""

from __future__ import annotations

import datetime as dt
import math
import os
import tomllib
from dataclasses import fields, is_dataclass
from pathlib import Path
from typing import Any

import pytest
import tomli_w
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from daq.calibration import load_calibration
from model.errors import ParameterError
from model.scenario import load_scenario
from model.tomlfile import MAX_USER_TOML_BYTES
from sensors.k3gn.config import load_config
from sensors.pickup import WheelPickupParams
from sensors.radar import RadarParams
from sensors.torque import TorqueTransducerParams

ROOT = Path(__file__).resolve().parents[2]
#: loader, and the shipped file a user would start from
LOADERS = {
    "scenario": (load_scenario, {"base": "26kn-15pct-12kmh", "load_kn": 26.0, "seed": 7, "faults": []}),
    "calibration": (
        lambda p: load_calibration(p, rolling_radius_m=0.6),
        tomllib.loads((ROOT / "daq" / "calibration.toml").read_text(encoding="utf-8")),
    ),
    "k3gn": (
        load_config,
        tomllib.loads((ROOT / "sensors" / "k3gn" / "k3gn.toml").read_text(encoding="utf-8")),
    ),
    "instruments": (
        lambda p: (
            TorqueTransducerParams.from_config(p),
            RadarParams.from_config(p),
            WheelPickupParams.from_config(p),
        ),
        tomllib.loads((ROOT / "sensors" / "data" / "instruments.toml").read_text(encoding="utf-8")),
    ),
}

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


def _paths(table: dict[str, Any], prefix: tuple = ()) -> list[tuple]:
    out = []
    for key, value in table.items():
        out.append((*prefix, key))
        if isinstance(value, dict):
            out += _paths(value, (*prefix, key))
        elif isinstance(value, list):
            for i, item in enumerate(value):
                if isinstance(item, dict):
                    out += _paths(item, (*prefix, key, i))
    return out


def _mutated(table: dict[str, Any], path: tuple, action: str, value: Any) -> dict[str, Any]:
    copy = tomllib.loads(tomli_w.dumps(table))
    *parents, last = path
    node: Any = copy
    for part in parents:
        node = node[part]
    if action == "replace":
        node[last] = value
    elif action == "drop":
        del node[last]
    else:
        node[f"{last}_unknown"] = value
    return copy


@st.composite
def hostile_files(draw: st.DrawFn, base: dict[str, Any]) -> dict[str, Any]:
    """``base`` with one to three mutations."""
    table = base
    for _ in range(draw(st.integers(1, 3))):
        paths = _paths(table)
        if not paths:
            break
        table = _mutated(
            table,
            draw(st.sampled_from(paths)),
            draw(st.sampled_from(["replace", "drop", "add"])),
            draw(HOSTILE),
        )
    return table


def _numbers(value: Any) -> list[float]:
    """Every number in a loaded object (dataclasses, tuples, dicts)."""
    if isinstance(value, bool):
        return []
    if isinstance(value, int | float):
        return [value]
    if is_dataclass(value):
        return [n for f in fields(value) for n in _numbers(getattr(value, f.name))]
    if isinstance(value, tuple | list):
        return [n for item in value for n in _numbers(item)]
    if isinstance(value, dict):
        return [n for item in value.values() for n in _numbers(item)]
    return []


def _load(kind: str, path: Path) -> None:
    try:
        loaded = LOADERS[kind][0](str(path))
    except ParameterError as exc:
        message = str(exc)
        assert "\n" not in message and str(path) in message and len(message) < 1000, message
        return
    # a file that loads holds only finite numbers (fault end_s = inf is "never ends")
    assert all(math.isfinite(n) or n == math.inf for n in _numbers(loaded)), loaded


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


def _fifo(tmp_path: Path) -> Path:
    path = tmp_path / "fifo.toml"
    os.mkfifo(path)
    return path


def _dev_zero(tmp_path: Path) -> Path:
    path = tmp_path / "zero.toml"
    path.symlink_to("/dev/zero")
    return path


def _large(tmp_path: Path) -> Path:
    path = tmp_path / "large.toml"
    path.write_text("# padding\n" * (MAX_USER_TOML_BYTES // 10 + 1), encoding="utf-8")
    return path


def _deep(tmp_path: Path) -> Path:
    path = tmp_path / "deep.toml"
    path.write_text("x = " + "[" * 5000 + "]" * 5000 + "\n", encoding="utf-8")
    return path


SPECIAL = {
    "a FIFO": (_fifo, r"not a regular file \(a FIFO\)$"),
    "a symlink to /dev/zero": (_dev_zero, r"not a regular file \(a character device\)$"),
    "over the size limit": (_large, rf"larger than the limit of {MAX_USER_TOML_BYTES} bytes$"),
    "nested 5000 deep": (_deep, r"not valid TOML \(nested too deeply\)$"),
}


@pytest.mark.parametrize("kind", LOADERS)
@pytest.mark.parametrize("case", SPECIAL)
def test_special_files_are_refused_without_reading_them_whole(tmp_path, kind, case):
    make, reason = SPECIAL[case]
    path = make(tmp_path)
    with pytest.raises(ParameterError, match=rf"'{path}': {reason}"):
        LOADERS[kind][0](str(path))
