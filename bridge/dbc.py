"""The LGP-30 bus contract, ``bridge/lgp30.dbc``, as a cantools database plus small look-ups.

The DBC is the single source of truth for identifiers, signals, scaling, ranges and cycle times;
every other module asks it instead of repeating its numbers.
"""

from __future__ import annotations

import functools
import re
from importlib import resources

import cantools
from cantools.database.can import Database, Message, Signal

from model.errors import ParameterError

#: package resource holding the DBC
DBC_RESOURCE = "lgp30.dbc"

_NS_PER_MS = 1_000_000


def dbc_text() -> str:
    """The DBC file's text exactly as shipped.

    Returns
    -------
    str
        The text of ``bridge/lgp30.dbc``.
    """
    return resources.files(__package__).joinpath(DBC_RESOURCE).read_text(encoding="utf-8")


@functools.cache
def load_database() -> Database:
    """The parsed DBC (strict: overlapping signals are an error), loaded once per process."""
    return cantools.database.load_string(dbc_text(), database_format="dbc", strict=True)


def message_by_id(frame_id: int, db: Database | None = None) -> Message:
    """The message with 11-bit identifier ``frame_id``; ParameterError if the DBC has none.

    Parameters
    ----------
    frame_id : int
        The 11-bit identifier.
    db : cantools.database.can.Database or None
        The DBC; None for the package's ``lgp30.dbc``.

    Returns
    -------
    cantools.database.can.Message
        The message.

    Raises
    ------
    model.errors.ParameterError
        If the DBC has none (the message lists the known identifiers).
    """
    db = load_database() if db is None else db
    try:
        return db.get_message_by_frame_id(frame_id)
    except KeyError:
        known = ", ".join(f"0x{m.frame_id:03X}" for m in db.messages)
        raise ParameterError(f"frame_id=0x{frame_id:X} is not in the DBC (known: {known})") from None


def message_by_name(name: str, db: Database | None = None) -> Message:
    """The message called ``name``; ParameterError if the DBC has none.

    Parameters
    ----------
    name : str
        The message name.
    db : cantools.database.can.Database or None
        The DBC; None for the package's ``lgp30.dbc``.

    Returns
    -------
    cantools.database.can.Message
        The message.

    Raises
    ------
    model.errors.ParameterError
        If the DBC has none (the message lists the known names).
    """
    db = load_database() if db is None else db
    try:
        return db.get_message_by_name(name)
    except KeyError:
        known = ", ".join(m.name for m in db.messages)
        raise ParameterError(f"message={name!r} is not in the DBC (known: {known})") from None


def cycle_time_ns(message: Message) -> int:
    """The message's ``GenMsgCycleTime`` [ms] in integer nanoseconds; ParameterError if it has none.

    Parameters
    ----------
    message : cantools.database.can.Message
        A DBC message.

    Returns
    -------
    int
        Its cycle time [ns].

    Raises
    ------
    model.errors.ParameterError
        If the message has no ``GenMsgCycleTime``.
    """
    if not message.cycle_time:
        raise ParameterError(f"message {message.name!r} has no GenMsgCycleTime in the DBC")
    return int(message.cycle_time) * _NS_PER_MS


def signal_modulus(message_name: str, signal_name: str, db: Database | None = None) -> int:
    """``2**length`` of an unsigned DBC signal: where a counter in it wraps.

    Parameters
    ----------
    message_name : str
        The message name.
    signal_name : str
        The signal name.
    db : cantools.database.can.Database or None
        The DBC; None for the package's ``lgp30.dbc``.

    Returns
    -------
    int
        ``2**length`` of the signal.
    """
    return 1 << message_by_name(message_name, db).get_signal_by_name(signal_name).length


def value_table(message_name: str, signal_name: str, db: Database | None = None) -> dict[str, int]:
    """A signal's DBC value table (``VAL_``) as UPPER_SNAKE name -> value (``PortLost`` -> ``PORT_LOST``).

    Parameters
    ----------
    message_name : str
        The message name.
    signal_name : str
        The signal name.
    db : cantools.database.can.Database or None
        The DBC; None for the package's ``lgp30.dbc``.

    Returns
    -------
    dict of str to int
        The table; empty if the signal has none.
    """
    choices = message_by_name(message_name, db).get_signal_by_name(signal_name).choices or {}
    return {re.sub(r"(?<=[a-z0-9])(?=[A-Z])", "_", str(text)).upper(): int(v) for v, text in choices.items()}


def signal_range(signal: Signal) -> tuple[float, float]:
    """The signal's physical ``[minimum, maximum]`` from the DBC; ParameterError if either is missing.

    Parameters
    ----------
    signal : cantools.database.can.Signal
        A DBC signal.

    Returns
    -------
    minimum : float
        Physical minimum [DBC unit].
    maximum : float
        Physical maximum [DBC unit].

    Raises
    ------
    model.errors.ParameterError
        If the DBC gives no ``[min|max]`` range.
    """
    if signal.minimum is None or signal.maximum is None:
        raise ParameterError(f"signal {signal.name!r} has no [min|max] range in the DBC")
    return float(signal.minimum), float(signal.maximum)


def bitrate(db: Database | None = None) -> int:
    """The bus bit rate [bit/s], the DBC's ``Baudrate`` attribute.

    Parameters
    ----------
    db : cantools.database.can.Database or None
        The DBC; None for the package's ``lgp30.dbc``.

    Returns
    -------
    int
        The bit rate [bit/s].
    """
    db = load_database() if db is None else db
    return int(db.dbc.attributes["Baudrate"].value)
