"""Which frames a replay sends: ``ID[:MASK]`` filters as candump and can.logger write them."""

from __future__ import annotations

from dataclasses import dataclass

from model.errors import ParameterError

#: the mask of a filter without one: every bit of an extended (29-bit) identifier
EXACT_MASK = 0x1FFF_FFFF


@dataclass(frozen=True)
class IdFilter:
    """Pass frames whose ``arbitration_id & mask == can_id & mask``.

    Parameters
    ----------
    can_id : int
        Identifier to match.
    mask : int, default EXACT_MASK
        Bits of the identifier compared (default: all 29).
    """

    can_id: int
    mask: int = EXACT_MASK

    def matches(self, arbitration_id: int) -> bool:
        """Whether a frame passes the filter.

        Parameters
        ----------
        arbitration_id : int
            The frame's identifier.

        Returns
        -------
        bool
            True if it equals ``can_id`` in the bits of ``mask``.
        """
        return (arbitration_id ^ self.can_id) & self.mask == 0


def parse_id_filter(text: str) -> IdFilter:
    """``"0x100"``, ``"256"``, ``"0x100:0x7F0"`` -> :class:`IdFilter` (hex with ``0x``, else decimal).

    Parameters
    ----------
    text : str
        The filter, ``ID[:MASK]``.

    Returns
    -------
    IdFilter
        The filter (mask :data:`EXACT_MASK` when none is given).

    Raises
    ------
    model.errors.ParameterError
        Naming ``--filter`` and ``text`` when it is not ``ID[:MASK]`` of non-negative integers
        below 2**29.
    """
    parts = text.split(":")
    try:
        if len(parts) > 2:
            raise ValueError
        values = [int(part.strip(), 0) for part in parts]
    except ValueError:
        raise ParameterError(
            f"--filter {text!r} is not ID[:MASK] (hex with 0x, or decimal: 0x100, 256, 0x100:0x7F0)"
        ) from None
    if any(not 0 <= value <= EXACT_MASK for value in values):
        raise ParameterError(f"--filter {text!r}: ID and MASK must lie in 0..0x1FFFFFFF")
    return IdFilter(*values)
