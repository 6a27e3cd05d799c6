"""Instrument parameters: bounds declared on dataclass fields, loaded from ``sensors/data/instruments.toml``.

A parameter dataclass declares each field with :func:`bounded`; :func:`schema_of` turns the
dataclass into a pydantic model of the validation layer (``model/schema.py``: strict types, finite
numbers, the declared bounds, no unknown key), which both :func:`check_bounds` (called from the
dataclass's ``__post_init__``) and :func:`load_params` (the ``from_config`` of every instrument) use:
a bad value raises :class:`model.errors.ParameterError` naming the file, ``<section>.<key>`` and
the value. Units are in the field names; where physics gives no narrower limit, a field's range is
the span of instruments of its kind (a shear modulus of 1 GPa .. 1 TPa, temperatures -60 .. 150
degC, time constants up to a day), so that a value off by orders of magnitude (1e300, 1e-300) is
refused rather than simulated.
"""

from __future__ import annotations

import operator
from collections.abc import Callable
from dataclasses import field, fields
from functools import cache
from pathlib import Path
from typing import Any, TypeVar

from pydantic import create_model

from model.errors import ParameterError
from model.schema import Bound, FileModel, model_of, validate
from model.tomlfile import read_packaged_toml, read_user_toml

T = TypeVar("T")

#: packaged default parameter file
DEFAULT_CONFIG = "data/instruments.toml"


def bounded(
    *, gt: float | None = None, ge: float | None = None, lt: float | None = None, le: float | None = None
) -> Any:
    """A dataclass field whose value must satisfy the given bounds (``gt < x``, ``ge <= x`` ...).

    Parameters
    ----------
    gt : float or None
        Exclusive lower bound (``gt < x``); None for none.
    ge : float or None
        Inclusive lower bound (``ge <= x``); None for none.
    lt : float or None
        Exclusive upper bound (``x < lt``); None for none.
    le : float or None
        Inclusive upper bound (``x <= le``); None for none.

    Returns
    -------
    dataclasses.Field
        The field, its bound in ``metadata["bound"]``.
    """
    return field(metadata={"bound": Bound("", gt=gt, ge=ge, lt=lt, le=le)})


@cache
def schema_of(cls: type, section: str) -> type[FileModel]:
    """The pydantic model of a file holding the parameter dataclass ``cls`` as a table.

    Parameters
    ----------
    section : str
        The table's name, ``[section]`` in the file.

    Returns
    -------
    type of FileModel
        The file's model: the table's field types, bounds and defaults (:func:`model.schema.model_of`).
    """
    return create_model(f"{cls.__name__}File", __base__=FileModel, **{section: (model_of(cls), ...)})


def check_bounds(params: object, section: str) -> None:
    """Raise ParameterError for the first field of ``params`` of the wrong type or outside its bounds.

    Parameters
    ----------
    params : object
        A parameter dataclass instance whose fields are declared with :func:`bounded`.
    section : str
        Its table name in the instrument file, named in the error.

    Raises
    ------
    model.errors.ParameterError
        For the first field of the wrong type or outside its bounds.
    """
    values = {f.name: getattr(params, f.name) for f in fields(params)}  # type: ignore[arg-type]
    validate(schema_of(type(params), section), {section: values}, "instrument parameters")


#: the orders :func:`check_order` checks, by the words of its error
_ORDERS: dict[str, Callable[[Any, Any], bool]] = {
    "must be below": operator.lt,
    "must not exceed": operator.le,
    "must exceed": operator.gt,
}


def check_order(params: object, section: str, key: str, order: str, other: str) -> None:
    """Check that one field of a parameter dataclass stands in an order to another.

    Parameters
    ----------
    params : object
        The parameter dataclass.
    section : str
        Its table in the instrument file, the start of the error.
    key : str
        The field that is checked.
    order : str
        ``"must be below"``, ``"must not exceed"`` or ``"must exceed"``.
    other : str
        The field it is compared with.

    Raises
    ------
    ParameterError
        Naming both fields and their values where the order does not hold.
    """
    value, bound = getattr(params, key), getattr(params, other)
    if not _ORDERS[order](value, bound):
        raise ParameterError(f"{section}.{key} = {value!r}: {order} {other} = {bound!r}")


def read_config(path: str | Path | None = None) -> dict[str, Any]:
    """The parsed instrument file: ``path``, or the packaged default when None.

    Parameters
    ----------
    path : str or pathlib.Path or None
        The instrument TOML file; None for the packaged ``sensors/data/instruments.toml``.

    Returns
    -------
    dict of str to Any
        The file's tables.
    """
    if path is None:
        return read_packaged_toml("sensors", DEFAULT_CONFIG)
    return read_user_toml(path, "instrument config")


def load_params(cls: type[T], section: str, path: str | Path | None = None) -> T:
    """Build ``cls`` from table ``[section]`` of the instrument file; every key must be known and typed.

    Keys without a dataclass default are required; an ``int`` or ``float`` field refuses a bool, a
    ``float`` field accepts an integer literal. ``cls`` is the parameter dataclass.

    Parameters
    ----------
    section : str
        The table of the instrument file holding its fields.
    path : str or pathlib.Path or None
        The instrument TOML file; None for the packaged default.

    Returns
    -------
    T
        The ``cls`` instance.

    Raises
    ------
    model.errors.ParameterError
        Naming the file, ``<section>.<key>`` and the value, for a missing section, an unknown,
        missing or mistyped key, or a value outside its bounds.
    """
    where = "instrument config" if path is None else f"instrument config {str(path)!r}"
    table = read_config(path).get(section)
    if not isinstance(table, dict):
        raise ParameterError(f"{where}: section [{section}] is missing")
    return params_from_table(cls, section, table, where)


def params_from_table(
    cls: type[T], section: str, table: dict[str, Any], where: str = "instrument config"
) -> T:
    """Build ``cls`` from a mapping of its field names (the checks of :func:`load_params`).

    ``cls`` is the parameter dataclass.

    Parameters
    ----------
    section : str
        The table name, named in errors.
    table : dict of str to Any
        The field values by name.
    where : str
        What the table came from, named in errors.

    Returns
    -------
    T
        The ``cls`` instance.

    Raises
    ------
    model.errors.ParameterError
        Prefixed by ``where``, as for :func:`load_params`.
    """
    checked = validate(schema_of(cls, section), {section: table}, where)
    try:  # the dataclass's own checks across keys name the key, not the file
        return cls(**dict(getattr(checked, section)))
    except ParameterError as exc:
        raise ParameterError(f"{where}: {exc}") from None
