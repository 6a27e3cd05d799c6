"""Hostile users' files for the reliability tests and the campaign: the loaders, the special files,
and seeded mutations of the shipped files by class of bad input (issue 13's list).

Shared by ``tests/reliability/test_hostile_files.py`` and ``bench/reliability_campaign.py``.
:func:`outcome` loads one file and says what happened: ``refused`` (one ParameterError line
naming the file), ``loaded`` (only finite numbers), or the failure ``traceback``, ``bad message``
or ``non-finite loaded``.
"""

from __future__ import annotations

import math
import os
import tomllib
from collections.abc import Callable, Iterator
from dataclasses import fields, is_dataclass
from pathlib import Path
from typing import Any

import numpy as np
import tomli_w

from daq.calibration import load_calibration
from model.errors import ParameterError
from model.scenario import load_scenario
from model.tomlfile import MAX_USER_TOML_BYTES
from sensors.k3gn.config import load_config
from sensors.pickup import WheelPickupParams
from sensors.radar import RadarParams
from sensors.torque import TorqueTransducerParams

ROOT = Path(__file__).resolve().parents[2]


def _shipped(*parts: str) -> dict[str, Any]:
    return tomllib.loads(ROOT.joinpath(*parts).read_text(encoding="utf-8"))


def _instruments(path: str) -> tuple[object, ...]:
    return tuple(cls.from_config(path) for cls in (TorqueTransducerParams, RadarParams, WheelPickupParams))


#: loader of each kind of user file, and the shipped table a user would start from
LOADERS: dict[str, tuple[Callable[[str], object], dict[str, Any]]] = {
    "scenario": (
        load_scenario,
        {
            "base": "26kn-15pct-12kmh",
            **_shipped("model", "data", "scenarios.toml")["defaults"],
            **_shipped("model", "data", "scenarios.toml")["scenario"]["26kn-15pct-12kmh"],
            "faults": [{"target": "radar", "fault": "dropout", "start_s": 10.0, "end_s": 12.5}],
        },
    ),
    "calibration": (lambda p: load_calibration(p, rolling_radius_m=0.6), _shipped("daq", "calibration.toml")),
    "k3gn": (load_config, _shipped("sensors", "k3gn", "k3gn.toml")),
    "instruments": (_instruments, _shipped("sensors", "data", "instruments.toml")),
}

#: hostile values by class (each refused wherever a number belongs)
VALUE_CLASSES: dict[str, tuple[Any, ...]] = {
    "overflowing (1e300)": (1e300, -1e300),
    "non-finite (inf, nan)": (math.inf, -math.inf, math.nan),
    "vanishing (1e-300)": (1e-300, -1e-300),
    "huge integer (1e9, 2**64)": (1_000_000_000, 2**64),
    "wrong type (string, bool, list, table)": ("26", True, [1.0], {"value": 1.0}),
}


#: classes that no file may hold anywhere (the others may be valid at some keys: 1e-300 where 0 is
#: allowed, 1e9 for a version word, a dropped key that the base scenario or k3gn.toml supplies)
MUST_REFUSE = (
    "overflowing (1e300)",
    "non-finite (inf, nan)",
    "wrong type (string, bool, list, table)",
    "unknown key",
)


def fifo(tmp: Path) -> Path:
    """A FIFO named ``*.toml`` (reading it would wait for a writer)."""
    os.mkfifo(tmp / "fifo.toml")
    return tmp / "fifo.toml"


def dev_zero(tmp: Path) -> Path:
    """A symlink ``*.toml`` to ``/dev/zero`` (reading it would never end)."""
    (tmp / "zero.toml").symlink_to("/dev/zero")
    return tmp / "zero.toml"


def oversize(tmp: Path) -> Path:
    """A file one line over the size limit."""
    (tmp / "large.toml").write_text("# padding\n" * (MAX_USER_TOML_BYTES // 10 + 1), encoding="utf-8")
    return tmp / "large.toml"


def deep(tmp: Path) -> Path:
    """An array nested 5000 deep (tomllib recurses once per level)."""
    (tmp / "deep.toml").write_text("x = " + "[" * 5000 + "]" * 5000 + "\n", encoding="utf-8")
    return tmp / "deep.toml"


#: special files, and the end of the error each must give
SPECIAL: dict[str, tuple[Callable[[Path], Path], str]] = {
    "FIFO": (fifo, "not a regular file (a FIFO)"),
    "symlink to /dev/zero": (dev_zero, "not a regular file (a character device)"),
    "over the size limit": (oversize, f"larger than the limit of {MAX_USER_TOML_BYTES} bytes"),
    "nested 5000 deep": (deep, "not valid TOML (nested too deeply)"),
}


def key_paths(
    table: dict[str, Any], keep: Callable[[Any], bool] = lambda value: True, prefix: tuple = ()
) -> list[tuple]:
    """The key paths of the values ``keep`` accepts (all by default) in ``table``, through tables and
    arrays of tables; a table's own path comes before its keys'."""
    out: list[tuple] = []
    for key, value in table.items():
        path = (*prefix, key)
        if keep(value):
            out.append(path)
        if isinstance(value, dict):
            out += key_paths(value, keep, path)
        elif isinstance(value, list):
            for i, item in enumerate(value):
                if isinstance(item, dict):
                    out += key_paths(item, keep, (*path, i))
    return out


def numeric_paths(table: dict[str, Any]) -> list[tuple]:
    """The key paths of every number (not bool) in ``table``, through tables and arrays of tables."""
    return key_paths(table, lambda value: isinstance(value, int | float) and not isinstance(value, bool))


def with_value(table: dict[str, Any], path: tuple, value: Any) -> dict[str, Any]:
    """A deep copy of ``table`` with the value at ``path`` replaced (or removed when ``value`` is None)."""
    copy = tomllib.loads(tomli_w.dumps(table))
    *parents, last = path
    node: Any = copy
    for part in parents:
        node = node[part]
    if value is None:
        del node[last]
    else:
        node[last] = value
    return copy


def mutated_files(rng: np.random.Generator, per_class: int) -> Iterator[tuple[str, str, dict[str, Any]]]:
    """``(kind, class, table)``: for each kind and value class, ``per_class`` numbers replaced by one
    of the class's values, then one unknown key and one dropped number."""
    for kind, (_, base) in LOADERS.items():
        for name, values in VALUE_CLASSES.items():
            # a fault's end_s = inf is "never ends", the one infinite value a file may hold
            paths = [
                p for p in numeric_paths(base) if not (name.startswith("non-finite") and p[-1] == "end_s")
            ]
            for k in rng.choice(len(paths), size=min(per_class, len(paths)), replace=False):
                yield kind, name, with_value(base, paths[k], values[int(rng.integers(len(values)))])
        paths = numeric_paths(base)
        path = paths[int(rng.integers(len(paths)))]
        yield kind, "unknown key", with_value(base, (*path[:-1], f"{path[-1]}_typo"), 1.0)
        yield kind, "missing key", with_value(base, paths[int(rng.integers(len(paths)))], None)


def _numbers(value: Any) -> list[float]:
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


def outcome(kind: str, path: Path) -> tuple[str, str]:
    """Load ``path`` as ``kind``: ``(outcome, message)``; see the module docstring."""
    try:
        loaded = LOADERS[kind][0](str(path))
    except ParameterError as exc:
        message = str(exc)
        good = "\n" not in message and str(path) in message and len(message) < 1000
        return ("refused" if good else "bad message"), message
    except Exception as exc:  # what the campaign looks for: reported, never raised
        return "traceback", f"{type(exc).__name__}: {exc}"
    # a fault's end_s = inf ("never ends") is the one infinite value a file may hold
    finite = all(math.isfinite(n) or n == math.inf for n in _numbers(loaded))
    return ("loaded" if finite else "non-finite loaded"), ""
