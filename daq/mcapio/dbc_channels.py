"""Decoded channels generated from the DBC: one ROS 2 message type per DBC message.

``lgp30_dbc/msg/<MessageName>`` is ``builtin_interfaces/Time stamp`` and one ``float64`` per signal,
in the DBC's physical units, named in snake_case (``BridgeCounts`` -> ``bridge_counts``). The values
are what :class:`bridge.batch_decode.BatchDecoder` decodes (frames it rejects are not on them).
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import cantools

from model.errors import ParameterError

PACKAGE = "lgp30_dbc"
_WORD_BOUNDARY = re.compile(r"(?<=[a-z0-9])(?=[A-Z])|(?<=[A-Z])(?=[A-Z][a-z])")


def snake_case(name: str) -> str:
    """``AdcFullScale`` -> ``adc_full_scale``, ``CompH`` -> ``comp_h`` (a ROS 2 field name).

    Parameters
    ----------
    name : str
        A DBC message or signal name in CamelCase.

    Returns
    -------
    str
        The snake_case name.

    Raises
    ------
    model.errors.ParameterError
        If the result is not a valid ROS 2 field name.
    """
    out = _WORD_BOUNDARY.sub("_", name).lower()
    if not re.fullmatch(r"[a-z][a-z0-9]*(_[a-z0-9]+)*", out):
        raise ParameterError(f"DBC name {name!r} gives no valid ROS 2 field name ({out!r})")
    return out


@dataclass(frozen=True)
class DecodedType:
    """One DBC message as a ROS 2 message type: field name per DBC signal name.

    Parameters
    ----------
    message_name : str
        The DBC message name.
    type_name : str
        The ROS 2 type, ``lgp30_dbc/msg/<MessageName>``.
    definition : str
        Its ``.msg`` text.
    fields : dict of str to str
        DBC signal name -> field name.
    """

    message_name: str
    type_name: str
    definition: str
    fields: dict[str, str]  # DBC signal name -> field name

    @property
    def topic(self) -> str:
        """The MCAP topic of the decoded message, ``/decoded/<MessageName>``."""
        return f"/decoded/{self.message_name}"


def decoded_types(database: cantools.database.can.Database) -> tuple[DecodedType, ...]:
    """A :class:`DecodedType` for every message of a DBC.

    Parameters
    ----------
    database : cantools.database.can.Database
        The DBC.

    Returns
    -------
    tuple of DecodedType
        One per message, in the database's order.

    Raises
    ------
    model.errors.ParameterError
        For a multiplexed message (not supported).
    """
    types = []
    for message in database.messages:
        if message.is_multiplexed():
            raise ParameterError(f"DBC message {message.name} is multiplexed; not supported")
        signals = message.signals
        fields = {s.name: snake_case(s.name) for s in signals}
        lines = [f"# {message.name} (0x{message.frame_id:X}) decoded from the DBC, physical units."]
        lines.append("builtin_interfaces/Time stamp")
        lines += [
            f"float64 {fields[s.name]}" + (f"  # [{s.unit}]" if s.unit else "") for s in message.signals
        ]
        types.append(
            DecodedType(
                message_name=message.name,
                type_name=f"{PACKAGE}/msg/{message.name}",
                definition="\n".join(lines) + "\n",
                fields=fields,
            )
        )
    return tuple(types)
