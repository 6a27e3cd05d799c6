"""The validation layer of every file a user writes: pydantic models with types, units and bounds.

Each file (scenario, calibration, instrument, K3GN) is described by a :class:`FileModel`: strict
types (a string is never a number, a bool never an integer), unknown keys refused, numbers finite
unless a field says otherwise, and every number declared with :func:`quantity` (its unit and
physical range). :func:`validate` turns pydantic's ``ValidationError`` into the project's one-line
:class:`ParameterError` naming the file, the key and the value; the command line's numeric options
use the same :class:`Bound` objects (``daq/cli/_args.py``).
"""

from __future__ import annotations

import dataclasses
import re
import reprlib
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cache
from typing import Annotated, Any, TypeVar, get_args, get_type_hints

from pydantic import BaseModel, ConfigDict, Field, TypeAdapter, ValidationError, create_model
from pydantic.fields import FieldInfo

from model.errors import ParameterError

M = TypeVar("M", bound=BaseModel)

_SHORT = reprlib.Repr()  # values in errors: short, and safe on deeply nested input
_SHORT.maxlevel, _SHORT.maxstring, _SHORT.maxother, _SHORT.maxlist, _SHORT.maxdict = 2, 60, 60, 4, 4


class FileModel(BaseModel):
    """Base of the file schemas: strict types, no unknown key, finite numbers, immutable."""

    model_config = ConfigDict(strict=True, extra="forbid", allow_inf_nan=False, frozen=True, defer_build=True)


@dataclass(frozen=True)
class Bound:
    """A physical range in ``unit`` (``gt < x``, ``ge <= x``, ``x < lt``, ``x <= le``) and why it holds.

    Parameters
    ----------
    unit : str
        Unit of the bounds and the value.
    ge : float, optional
        Inclusive lower bound.
    gt : float, optional
        Exclusive lower bound.
    le : float, optional
        Inclusive upper bound.
    lt : float, optional
        Exclusive upper bound.
    reason : str, default ''
        Why the range holds (quoted in the errors).
    """

    unit: str
    ge: float | None = None
    gt: float | None = None
    le: float | None = None
    lt: float | None = None
    reason: str = ""

    def field(self, description: str, default: Any = ..., *, allow_inf: bool = False) -> Any:
        """A pydantic ``Field`` with these bounds.

        Parameters
        ----------
        description : str
            Names the quantity.
        default : Any, optional
            Default value; none (required) when left out.
        allow_inf : bool, default False
            Whether infinite values are accepted.

        Returns
        -------
        Any
            The pydantic ``FieldInfo``, carrying the unit and the reason in its JSON schema.
        """
        return Field(
            default,
            ge=self.ge,
            gt=self.gt,
            le=self.le,
            lt=self.lt,
            allow_inf_nan=True if allow_inf else None,
            description=description,
            json_schema_extra={"unit": self.unit, "reason": self.reason},
        )

    def refusal(self, value: float | int) -> str | None:
        """Why ``value`` is refused (not finite, out of range, a bool).

        Parameters
        ----------
        value : float or int
            The value to check.

        Returns
        -------
        str or None
            The reason, or None when it is valid.
        """
        kind = int if isinstance(value, int) and not isinstance(value, bool) else float
        try:
            _checker(self, kind).validate_python(value)
        except ValidationError as exc:
            error = exc.errors()[0]
            return _reason(error, self.unit) + _notes(self.reason if error["type"] in _SYMBOLS else "")
        return None

    def check(self, value: float | int, name: str) -> float | int:
        """``value`` if it is finite and inside the range.

        Parameters
        ----------
        value : float or int
            The value to check.
        name : str
            Names the value in the error.

        Returns
        -------
        float or int
            ``value`` unchanged.

        Raises
        ------
        ParameterError
            Naming ``name``, when the value is refused.
        """
        reason = self.refusal(value)
        if reason is not None:
            raise ParameterError(f"{name} = {_SHORT.repr(value)}: {reason}")
        return value


@cache
def _checker(bound: Bound, kind: type) -> TypeAdapter[Any]:
    return TypeAdapter(
        Annotated[kind, bound.field("value")], config=ConfigDict(strict=True, allow_inf_nan=False)
    )


def quantity(bound: Bound, description: str, default: Any = ..., *, allow_inf: bool = False) -> Any:
    """Shorthand for ``bound.field(description, default)`` in a model's class body.

    Parameters
    ----------
    bound : Bound
        The quantity's unit and range.
    description : str
        Names the quantity.
    default : Any, optional
        Default value; none (required) when left out.
    allow_inf : bool, default False
        Whether infinite values are accepted.

    Returns
    -------
    Any
        The pydantic ``FieldInfo``.
    """
    return bound.field(description, default, allow_inf=allow_inf)


def _field_of(model: type[BaseModel], loc: tuple[int | str, ...]) -> FieldInfo | None:
    """The field of ``model`` at ``loc`` (through nested models and lists of them), or None."""
    info: FieldInfo | None = None
    current: Any = model
    for part in loc:
        if isinstance(part, int):
            continue
        fields = getattr(current, "model_fields", None)
        if not isinstance(fields, Mapping) or part not in fields:
            return None
        info = fields[part]
        current = info.annotation
        for arg in get_args(current):  # list[Model], Model | None
            if isinstance(arg, type) and issubclass(arg, BaseModel):
                current = arg
    return info


def _key(loc: tuple[int | str, ...]) -> str:
    text = ""
    for part in loc:
        if part != "[key]":  # pydantic's mark of a refused mapping key: the key itself is named
            text += f"[{part}]" if isinstance(part, int) else (f".{part}" if text else str(part))
    return text


_NAMED = re.compile(r"^\w+ = ")
_SHOULD = re.compile(r"^(Input|String|List|Dictionary|Tuple) should")
_INSTANCE = re.compile(r" or instance of \w+")
_SYMBOLS = {"greater_than": ">", "greater_than_equal": ">=", "less_than": "<", "less_than_equal": "<="}


def _reason(error: Mapping[str, Any], unit: str = "") -> str:
    """Why the value is refused (a range with its unit)."""
    kind, ctx = error["type"], error.get("ctx") or {}
    if kind in _SYMBOLS:
        return f"must be {_SYMBOLS[kind]} {next(iter(ctx.values())):g}{' ' + unit if unit else ''}"
    if kind == "finite_number":
        return "must be a finite number"
    if kind == "extra_forbidden":
        return "unknown key"
    text = _SHOULD.sub("must", str(error["msg"]).removeprefix("Value error, "))
    return _INSTANCE.sub("", text)


def _notes(*parts: str) -> str:
    text = "; ".join(p for p in parts if p)
    return f" ({text})" if text else ""


@cache
def model_of(cls: type) -> type[FileModel]:
    """The :class:`FileModel` of the parameter dataclass ``cls``.

    Returns
    -------
    type of FileModel
        A model with the dataclass's fields' types and defaults, and the :class:`Bound` of a field
        declared with ``field(metadata={"bound": ...})``.
    """
    hints = get_type_hints(cls)
    table: dict[str, Any] = {}
    for f in dataclasses.fields(cls):
        default = ... if f.default is dataclasses.MISSING else f.default
        bound = f.metadata.get("bound")
        table[f.name] = (hints[f.name], Field(default) if bound is None else bound.field("", default))
    return create_model(f"{cls.__name__}Table", __base__=FileModel, **table)


def validate(model: type[M], data: Any, where: str) -> M:
    """``data`` as ``model``, or one ParameterError.

    Parameters
    ----------
    model : type of BaseModel
        The schema.
    data : Any
        The parsed file.
    where : str
        Names the file in the error.

    Returns
    -------
    BaseModel
        An instance of ``model``.

    Raises
    ------
    ParameterError
        ``"<where>: <key> = <value>: <reason>"``, or ``"<where>: nested too deeply"``.
    """
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        raise ParameterError(describe(exc, model, where)) from None
    except RecursionError:
        raise ParameterError(f"{where}: nested too deeply") from None


def describe(exc: ValidationError, model: type[BaseModel], where: str) -> str:
    """The first error of ``exc`` on one line, naming ``where``, the key, the value and its unit.

    Parameters
    ----------
    exc : pydantic.ValidationError
        The validation error.
    model : type of BaseModel
        The schema that refused the data.
    where : str
        Names the file.

    Returns
    -------
    str
        The one-line message.
    """
    error = exc.errors()[0]
    loc = tuple(error["loc"])
    key, info = _key(loc), _field_of(model, loc)
    extra = info.json_schema_extra if info is not None else None
    unit, why = (str(extra["unit"]), str(extra["reason"])) if isinstance(extra, dict) else ("", "")
    what = info.description or "" if info is not None else ""
    if error["type"] == "missing":
        return f"{where}: {key}: missing{_notes(what)}"
    if error["type"] == "value_error":  # a check across keys: its message starts "<key> = <value>"
        reason = _reason(error)
        return f"{where}: {key + ('.' if _NAMED.match(reason) else ': ') if key else ''}{reason}"
    value = _SHORT.repr(error["input"])
    in_range = error["type"] in _SYMBOLS
    lead = f"{key} = {value}" if key else value
    return f"{where}: {lead}: {_reason(error, unit)}{_notes(what, why if in_range else '')}"
