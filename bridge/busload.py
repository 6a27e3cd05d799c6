"""Worst-case bus load of the DBC's cyclic messages on a classic CAN bus.

An 11-bit standard data frame of ``n`` data bytes takes

    bits(n) = 44 + 8 n + 3 + floor((34 + 8 n - 1) / 4)

bit times: 44 bits of frame overhead (SOF, ID, RTR, IDE, r0, DLC, CRC, delimiters, ACK, EOF), the
data, the 3-bit interframe space and the worst-case stuff bits over the 34 + 8 n stuffed bits
(Davis et al., "Controller Area Network (CAN) schedulability analysis", Real-Time Systems 35, 2007).
"""

from __future__ import annotations

from dataclasses import dataclass

from cantools.database.can import Database

from bridge.dbc import bitrate as dbc_bitrate
from bridge.dbc import cycle_time_ns, load_database
from model.constants import NS_PER_S
from model.errors import ParameterError


def frame_bits(dlc: int) -> int:
    """Worst-case bit times of an 11-bit data frame with ``dlc`` data bytes (0..8), with stuffing and IFS.

    bits(n) = 44 + 8 n + 3 + floor((34 + 8 n - 1) / 4).

    Parameters
    ----------
    dlc : int
        Data bytes n, 0..8.

    Returns
    -------
    int
        Bit times of the frame.

    Raises
    ------
    model.errors.ParameterError
        If ``dlc`` is outside 0..8.

    References
    ----------
    R. I. Davis et al., "Controller Area Network (CAN) schedulability analysis", Real-Time Systems
    35 (2007).
    """
    if not 0 <= dlc <= 8:
        raise ParameterError(f"dlc={dlc} must be in 0..8")
    return 44 + 8 * dlc + 3 + (34 + 8 * dlc - 1) // 4


@dataclass(frozen=True)
class MessageLoad:
    """One cyclic message's share of the bus.

    Parameters
    ----------
    name : str
        The DBC message name.
    frame_id : int
        Its 11-bit identifier.
    dlc : int
        Its data bytes.
    cycle_ns : int
        Its cycle time [ns].
    bits_per_frame : int
        Worst-case bit times of one frame (:func:`frame_bits`).
    """

    name: str
    frame_id: int
    dlc: int
    cycle_ns: int
    bits_per_frame: int

    @property
    def frames_per_s(self) -> float:
        """Frames per second [1/s]."""
        return NS_PER_S / self.cycle_ns

    @property
    def bits_per_s(self) -> float:
        """Worst-case bit times per second [bit/s]."""
        return self.bits_per_frame * self.frames_per_s


@dataclass(frozen=True)
class BusLoad:
    """Load of all cyclic messages at ``bitrate`` [bit/s]; :attr:`fraction` is 0..1 of the bus.

    Parameters
    ----------
    bitrate : int
        Bus bit rate [bit/s].
    messages : tuple of MessageLoad
        Each cyclic message's share.
    """

    bitrate: int
    messages: tuple[MessageLoad, ...]

    @property
    def frames_per_s(self) -> float:
        """Frames per second of all messages [1/s]."""
        return sum(m.frames_per_s for m in self.messages)

    @property
    def bits_per_s(self) -> float:
        """Worst-case bit times per second of all messages [bit/s]."""
        return sum(m.bits_per_s for m in self.messages)

    @property
    def fraction(self) -> float:
        """Worst-case share of the bus, bits_per_s / bitrate (0..1 when it fits)."""
        return self.bits_per_s / self.bitrate


def bus_load(db: Database | None = None, bitrate: int | None = None) -> BusLoad:
    """Worst-case load of ``db``'s messages (package DBC by default) at ``bitrate`` (DBC's by default).

    Parameters
    ----------
    db : cantools.database.can.Database or None
        The DBC; None for the package's ``lgp30.dbc``.
    bitrate : int or None
        Bus bit rate [bit/s]; None for the DBC's.

    Returns
    -------
    BusLoad
        Every message's share and the total.

    Raises
    ------
    model.errors.ParameterError
        If the bit rate is not > 0.
    """
    db = load_database() if db is None else db
    rate = dbc_bitrate(db) if bitrate is None else bitrate
    if rate <= 0:
        raise ParameterError(f"bitrate={rate} must be > 0")
    return BusLoad(
        bitrate=rate,
        messages=tuple(
            MessageLoad(m.name, m.frame_id, m.length, cycle_time_ns(m), frame_bits(m.length))
            for m in db.messages
        ),
    )
