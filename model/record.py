"""Read-only value records that the compiled physics step builds at every step, cheaply.

A subclass names its fields in order in ``_fields`` (as a named tuple does), takes them as its
``__slots__``, and sets each once, as ``Final``, in ``__init__``.
Compiled by mypyc, it is a native class: building one costs about a fifteenth of a named tuple's
(whose constructor stays a Python function), and its fields cannot be set (``AttributeError``);
as pure Python, ``__slots__`` refuses new attributes and the type checker refuses assignments.
Records compare, hash and print by their fields' values, in ``_fields`` order, and are rebuilt from
them when copied or sent to another process (``__reduce__``).
"""

from __future__ import annotations

from typing import Any, ClassVar


class Record:
    """Base of the read-only value records (see the module's docstring)."""

    __slots__: ClassVar[tuple[str, ...]] = ()
    #: the fields' names, in order
    _fields: ClassVar[tuple[str, ...]] = ()

    def values(self) -> tuple[Any, ...]:
        """The fields' values, in ``_fields`` order.

        Returns
        -------
        tuple
            One value a field.
        """
        return tuple([getattr(self, name) for name in type(self)._fields])

    def as_dict(self) -> dict[str, Any]:
        """The fields by name, in ``_fields`` order.

        Returns
        -------
        dict
            Field name to value.
        """
        return {name: getattr(self, name) for name in type(self)._fields}

    def __eq__(self, other: object) -> bool:
        if type(other) is not type(self) or not isinstance(other, Record):
            return NotImplemented
        return self.values() == other.values()

    def __hash__(self) -> int:
        return hash(self.values())

    def __repr__(self) -> str:
        fields = ", ".join(f"{name}={value!r}" for name, value in self.as_dict().items())
        return f"{type(self).__name__}({fields})"

    def __reduce__(self) -> tuple[type[Record], tuple[Any, ...]]:
        return type(self), self.values()
