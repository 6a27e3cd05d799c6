"""Decoded channels generated from the DBC: one ROS 2 message type per DBC message.

``lgp30_dbc/msg/<MessageName>`` is ``builtin_interfaces/Time stamp`` and one ``float64`` per signal,
in the DBC's physical units, named in snake_case (``BridgeCounts`` -> ``bridge_counts``). Frames are
decoded with numpy, all frames of a message at once, from the DBC's bit layout:
``physical = raw * scale + offset``.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import cantools
import numpy as np

from model.errors import ParameterError

PACKAGE = "lgp30_dbc"
_WORD_BOUNDARY = re.compile(r"(?<=[a-z0-9])(?=[A-Z])|(?<=[A-Z])(?=[A-Z][a-z])")


def snake_case(name: str) -> str:
    """``AdcFullScale`` -> ``adc_full_scale``, ``CompH`` -> ``comp_h`` (a ROS 2 field name)."""
    out = _WORD_BOUNDARY.sub("_", name).lower()
    if not re.fullmatch(r"[a-z][a-z0-9]*(_[a-z0-9]+)*", out):
        raise ParameterError(f"DBC name {name!r} gives no valid ROS 2 field name ({out!r})")
    return out


@dataclass(frozen=True)
class SignalLayout:
    """Where a signal sits in the 64-bit frame word and how to scale it."""

    field: str
    lsb: int  # bit position of the least significant bit in the little- or big-endian word
    length: int
    big_endian: bool
    signed: bool
    is_float: bool
    scale: float
    offset: float
    unit: str


@dataclass(frozen=True)
class DecodedType:
    """One DBC message as a ROS 2 message type and a vectorised decoder."""

    frame_id: int
    length: int
    message_name: str
    type_name: str
    definition: str
    signals: tuple[SignalLayout, ...]

    @property
    def topic(self) -> str:
        return f"/decoded/{self.message_name}"

    def decode(self, data: np.ndarray) -> dict[str, np.ndarray]:
        """Physical values (float64) of every signal of ``data`` ((n, 8) uint8, zero-padded)."""
        padded = np.ascontiguousarray(data, dtype=np.uint8)
        little = padded.view("<u8").reshape(-1)
        big = padded.view(">u8").reshape(-1)
        out = {}
        for signal in self.signals:
            word = big if signal.big_endian else little
            raw = (word >> np.uint64(signal.lsb)) & np.uint64((1 << signal.length) - 1)
            if signal.is_float:
                value = raw.astype("<u4").view("<f4") if signal.length == 32 else raw.view("<f8")
                value = value.astype(np.float64)
            elif signal.signed:
                sign = np.uint64(1 << (signal.length - 1))
                value = (raw ^ sign).astype(np.int64) - np.int64(sign)
            else:
                value = raw
            out[signal.field] = value * signal.scale + signal.offset
        return out


def _layout(signal: cantools.database.can.Signal) -> SignalLayout:
    if signal.byte_order == "big_endian":
        byte, bit = divmod(signal.start, 8)
        lsb = 8 * (7 - byte) + bit - signal.length + 1
    else:
        lsb = signal.start
    if signal.is_float and signal.length not in (32, 64):
        raise ParameterError(f"float signal {signal.name} has length {signal.length}, not 32 or 64")
    return SignalLayout(
        field=snake_case(signal.name),
        lsb=lsb,
        length=signal.length,
        big_endian=signal.byte_order == "big_endian",
        signed=signal.is_signed,
        is_float=signal.is_float,
        scale=float(signal.scale),
        offset=float(signal.offset),
        unit=signal.unit or "",
    )


def decoded_types(database: cantools.database.can.Database) -> tuple[DecodedType, ...]:
    """A :class:`DecodedType` for every message of ``database`` (multiplexed messages refused)."""
    types = []
    for message in database.messages:
        if message.is_multiplexed():
            raise ParameterError(f"DBC message {message.name} is multiplexed; not supported")
        signals = tuple(_layout(s) for s in message.signals)
        lines = [f"# {message.name} (0x{message.frame_id:X}) decoded from the DBC, physical units."]
        lines.append("builtin_interfaces/Time stamp")
        lines += [f"float64 {s.field}" + (f"  # [{s.unit}]" if s.unit else "") for s in signals]
        types.append(
            DecodedType(
                frame_id=message.frame_id,
                length=message.length,
                message_name=message.name,
                type_name=f"{PACKAGE}/msg/{message.name}",
                definition="\n".join(lines) + "\n",
                signals=signals,
            )
        )
    return tuple(types)
