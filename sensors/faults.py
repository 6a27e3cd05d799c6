"""Injected faults: the one check and switch every instrument's ``inject`` uses."""

from __future__ import annotations

from model.errors import ParameterError


def switch_fault(active: set[str], fault: str, on: bool, known: tuple[str, ...], instrument: str) -> None:
    """Add ``fault`` to (``on``) or remove it from the ``active`` faults of ``instrument``.

    Raises ParameterError, naming the instrument and the fault, if ``fault`` is not one of ``known``.
    """
    if fault not in known:
        raise ParameterError(f"{instrument} fault {fault!r}: unknown (expected one of {', '.join(known)})")
    (active.add if on else active.discard)(fault)
