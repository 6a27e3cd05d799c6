"""Instrument parameters: bounds declared on dataclass fields, loaded from ``sensors/data/instruments.toml``.

A parameter dataclass declares each field with :func:`bounded`; :func:`check_bounds` (called from the
dataclass's ``__post_init__``) and :func:`load_params` (the ``from_config`` of every instrument) raise
:class:`model.errors.ParameterError` naming ``<section>.<key>`` and the offending value.
"""

from __future__ import annotations

import math
from dataclasses import MISSING, field, fields
from pathlib import Path
from typing import Any, TypeVar

from model.errors import ParameterError
from model.tomlfile import read_packaged_toml, read_user_toml

T = TypeVar("T")

#: packaged default parameter file
DEFAULT_CONFIG = "data/instruments.toml"

_TYPES = {"float": float, "int": int, "bool": bool}


def bounded(
    *, gt: float | None = None, ge: float | None = None, lt: float | None = None, le: float | None = None
) -> Any:
    """A dataclass field whose value must satisfy the given bounds (``gt < x``, ``ge <= x`` ...)."""
    return field(metadata={"gt": gt, "ge": ge, "lt": lt, "le": le})


def check_bounds(params: object, section: str) -> None:
    """Raise ParameterError for the first field of ``params`` outside its declared bounds."""
    for f in fields(params):  # type: ignore[arg-type]
        value = getattr(params, f.name)
        if isinstance(value, bool) or not isinstance(value, int | float):
            continue
        if not math.isfinite(value):
            raise ParameterError(f"{section}.{f.name} = {value!r}: must be finite")
        meta = f.metadata
        for op, ok in (
            ("gt", lambda v, b: v > b),
            ("ge", lambda v, b: v >= b),
            ("lt", lambda v, b: v < b),
            ("le", lambda v, b: v <= b),
        ):
            bound = meta.get(op)
            if bound is not None and not ok(value, bound):
                symbol = {"gt": ">", "ge": ">=", "lt": "<", "le": "<="}[op]
                raise ParameterError(f"{section}.{f.name} = {value!r}: must be {symbol} {bound}")


def read_config(path: str | Path | None = None) -> dict[str, Any]:
    """The parsed instrument file: ``path``, or the packaged default when None."""
    if path is None:
        return read_packaged_toml("sensors", DEFAULT_CONFIG)
    return read_user_toml(path, "instrument config")


def load_params(cls: type[T], section: str, path: str | Path | None = None) -> T:
    """Build ``cls`` from table ``[section]`` of the instrument file; every key must be known and typed.

    Keys without a dataclass default are required; an ``int`` or ``float`` field refuses a bool, a
    ``float`` field accepts an integer literal.
    """
    table = read_config(path).get(section)
    if not isinstance(table, dict):
        raise ParameterError(f"instrument config: section [{section}] is missing")
    return params_from_table(cls, section, table)


def params_from_table(cls: type[T], section: str, table: dict[str, Any]) -> T:
    """Build ``cls`` from a mapping of its field names (the checks of :func:`load_params`)."""
    known = {f.name: f for f in fields(cls)}  # type: ignore[arg-type]
    unknown = sorted(set(table) - set(known))
    if unknown:
        raise ParameterError(f"{section}.{unknown[0]} = {table[unknown[0]]!r}: unknown parameter")
    values: dict[str, Any] = {}
    for name, f in known.items():
        if name not in table:
            if f.default is MISSING:
                raise ParameterError(f"{section}.{name}: missing parameter")
            continue
        values[name] = _typed(section, name, str(f.type), table[name])
    return cls(**values)


def _typed(section: str, name: str, type_name: str, value: Any) -> Any:
    wanted = _TYPES[type_name]
    ok = (
        isinstance(value, bool)
        if wanted is bool
        else isinstance(value, int | float)
        and not isinstance(value, bool)
        and (wanted is float or isinstance(value, int))
    )
    if not ok:
        raise ParameterError(f"{section}.{name} = {value!r}: must be of type {type_name}")
    return wanted(value)
