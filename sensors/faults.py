"""Injected faults: the one check and switch every instrument's ``inject`` uses."""

from __future__ import annotations

from model.errors import ParameterError


def switch_fault(active: set[str], fault: str, on: bool, known: tuple[str, ...], instrument: str) -> None:
    """Add ``fault`` to (``on``) or remove it from the ``active`` faults of ``instrument``.

    Parameters
    ----------
    active : set of str
        The instrument's active faults, changed in place.
    fault : str
        The fault to switch.
    on : bool
        True to add it, False to remove it.
    known : tuple of str
        The faults the instrument knows.
    instrument : str
        The instrument's name, for the error.

    Raises
    ------
    model.errors.ParameterError
        Naming the instrument and the fault, if ``fault`` is not one of ``known``.
    """
    if fault not in known:
        raise ParameterError(f"{instrument} fault {fault!r}: unknown (expected one of {', '.join(known)})")
    (active.add if on else active.discard)(fault)
