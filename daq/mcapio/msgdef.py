"""ROS 2 ``.msg`` definitions: parse the fields, resolve dependencies, concatenate the schema text.

Only what fixed-layout CDR recordings need: primitive fields, fixed-size arrays of primitives,
unbounded ``string`` and nested messages. Constants, sequences and bounded types are refused.
The concatenated text follows ROS 2 / rosbag2 (and ``mcap-ros2-support``): the type's own text,
then for every dependency a line of 80 ``=``, ``MSG: pkg/Name`` and its text.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple

from model.errors import ParameterError

#: numpy format of each CDR primitive (little-endian; byte order is applied by the layout)
PRIMITIVE_FORMATS = {
    "bool": "u1",
    "byte": "u1",
    "char": "u1",
    "int8": "i1",
    "uint8": "u1",
    "int16": "i2",
    "uint16": "u2",
    "int32": "i4",
    "uint32": "u4",
    "int64": "i8",
    "uint64": "u8",
    "float32": "f4",
    "float64": "f8",
}
STRING = "string"
SEPARATOR = "=" * 80

_FIELD = re.compile(r"^(?P<type>[A-Za-z][\w/]*)(?:\[(?P<size>\d+)\])?\s+(?P<name>[a-z][a-z0-9_]*)$")


@dataclass(frozen=True)
class FieldSpec:
    """One field of a message: ``type_name`` is a primitive, ``string`` or ``pkg/msg/Name``.

    Parameters
    ----------
    name : str
        The field name.
    type_name : str
        A primitive, ``string`` or ``pkg/msg/Name``.
    array_length : int or None, default None
        Length of a fixed-size array (None: a single value).
    """

    name: str
    type_name: str
    array_length: int | None = None


class Leaf(NamedTuple):
    """A primitive or string at ``path`` (dotted) of a flattened message.

    A named tuple, not a dataclass: layouts are cached by their leaves, and a tuple hashes in C.

    Parameters
    ----------
    path : str
        Dotted path of the field in the message (``header.stamp.sec``).
    type_name : str
        A primitive or ``string``.
    array_length : int or None, default None
        Length of a fixed-size array (None: a single value).
    """

    path: str
    type_name: str
    array_length: int | None = None


def full_type_name(type_name: str, package: str) -> str:
    """``pkg/msg/Name`` of a field type written ``pkg/Name``, ``pkg/msg/Name`` or ``Name``.

    Parameters
    ----------
    type_name : str
        The type as written in a ``.msg`` file.
    package : str
        The package of the message holding the field (for a bare ``Name``).

    Returns
    -------
    str
        ``pkg/msg/Name``, or ``type_name`` itself for a primitive or ``string``.
    """
    if type_name in PRIMITIVE_FORMATS or type_name == STRING:
        return type_name
    parts = type_name.split("/")
    if len(parts) == 1:
        return f"{package}/msg/{parts[0]}"
    return f"{parts[0]}/msg/{parts[-1]}"


def parse_fields(text: str, type_name: str) -> tuple[FieldSpec, ...]:
    """The fields of one ``.msg`` text (comments, constants and blank lines ignored).

    Parameters
    ----------
    text : str
        The ``.msg`` text.
    type_name : str
        Its type, ``pkg/msg/Name`` (nested types without a package are taken to be in ``pkg``).

    Returns
    -------
    tuple of FieldSpec
        The fields, in order.

    Raises
    ------
    model.errors.ParameterError
        For a line that is not a supported field.
    """
    package = type_name.split("/")[0]
    fields = []
    for raw in text.splitlines():
        line = raw.split("#", 1)[0].strip()
        if not line or "=" in line:  # blank, comment or constant (constants are not serialised)
            continue
        match = _FIELD.match(" ".join(line.split()))
        if match is None:
            raise ParameterError(f"unsupported line in the definition of {type_name}: {raw.strip()!r}")
        size = match["size"]
        fields.append(
            FieldSpec(
                name=match["name"],
                type_name=full_type_name(match["type"], package),
                array_length=None if size is None else int(size),
            )
        )
    return tuple(fields)


class MessageRegistry:
    """Message definitions by ``pkg/msg/Name``; unknown types are asked of ``lookup``.

    Parameters
    ----------
    lookup : callable
        Gives the ``.msg`` text of a type ``pkg/msg/Name`` not registered (e.g.
        :func:`daq.msg.definition_text`).
    """

    def __init__(self, lookup: Callable[[str], str]) -> None:
        self._lookup = lookup
        self._texts: dict[str, str] = {}
        self._fields: dict[str, tuple[FieldSpec, ...]] = {}

    def register_schema_text(self, type_name: str, text: str) -> None:
        """Add a type and its dependencies from a concatenated ``ros2msg`` schema text.

        Parameters
        ----------
        type_name : str
            The message type, ``pkg/msg/Name``.
        text : str
            The schema text: the type's own text, then per dependency a line of ``=``, ``MSG: pkg/Name``
            and its text.
        """
        parts = re.split(r"^={3,}\s*$", text, flags=re.MULTILINE)
        self.register(type_name, parts[0])
        for part in parts[1:]:
            match = re.match(r"\s*MSG:\s*(\S+)\s*\n", part)
            if match is None:
                raise ParameterError(f"schema text of {type_name}: a dependency lacks its 'MSG:' line")
            self.register(full_type_name(match[1], ""), part[match.end() :])

    def register(self, type_name: str, text: str) -> None:
        """Add (or replace) the definition of a type.

        Parameters
        ----------
        type_name : str
            The message type, ``pkg/msg/Name``.
        text : str
            Its ``.msg`` text, without dependencies.
        """
        self._fields[type_name] = parse_fields(text, type_name)
        self._texts[type_name] = text

    def fields(self, type_name: str) -> tuple[FieldSpec, ...]:
        """The fields of a type, registering it from ``lookup`` if unknown.

        Parameters
        ----------
        type_name : str
            The message type, ``pkg/msg/Name``.

        Returns
        -------
        tuple of FieldSpec
            Its fields, in order.
        """
        if type_name not in self._fields:
            self.register(type_name, self._lookup(type_name))
        return self._fields[type_name]

    def dependencies(self, type_name: str) -> list[str]:
        """Nested message types of a type, depth first, each once.

        Parameters
        ----------
        type_name : str
            The message type, ``pkg/msg/Name``.

        Returns
        -------
        list of str
            The nested types, ``pkg/msg/Name``.
        """
        found: list[str] = []

        def visit(name: str) -> None:
            for spec in self.fields(name):
                nested = spec.type_name
                if nested not in PRIMITIVE_FORMATS and nested != STRING and nested not in found:
                    found.append(nested)
                    visit(nested)

        visit(type_name)
        return found

    def schema_text(self, type_name: str) -> str:
        """The concatenated ``ros2msg`` schema text of a type with its dependencies.

        Parameters
        ----------
        type_name : str
            The message type, ``pkg/msg/Name``.

        Returns
        -------
        str
            The type's text, then for every dependency a line of 80 ``=``, ``MSG: pkg/Name`` and its text.
        """
        self.fields(type_name)
        parts = [self._texts[type_name].rstrip("\n")]
        for dependency in self.dependencies(type_name):
            package, _, name = dependency.partition("/msg/")
            parts.append(f"{SEPARATOR}\nMSG: {package}/{name}\n{self._texts[dependency].rstrip()}")
        return "\n".join(parts) + "\n"

    def leaves(self, type_name: str) -> tuple[Leaf, ...]:
        """The message flattened to its primitives and strings, in serialisation order.

        Parameters
        ----------
        type_name : str
            The message type, ``pkg/msg/Name``.

        Returns
        -------
        tuple of Leaf
            Its leaves.

        Raises
        ------
        model.errors.ParameterError
            For an array of strings or of messages (not supported).
        """
        out: list[Leaf] = []

        def visit(name: str, prefix: str) -> None:
            for spec in self.fields(name):
                path = f"{prefix}{spec.name}"
                if spec.type_name in PRIMITIVE_FORMATS or spec.type_name == STRING:
                    if spec.type_name == STRING and spec.array_length is not None:
                        raise ParameterError(f"arrays of strings are not supported: {name}.{path}")
                    out.append(Leaf(path, spec.type_name, spec.array_length))
                elif spec.array_length is not None:
                    raise ParameterError(f"arrays of messages are not supported: {name}.{path}")
                else:
                    visit(spec.type_name, f"{path}.")

        visit(type_name, "")
        return tuple(out)
