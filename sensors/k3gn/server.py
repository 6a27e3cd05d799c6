"""Serving a K3GN protocol server on a serial port: pyserial ports, ``serial_for_url`` or a pty.

:class:`SerialServer` reads what arrives, feeds the protocol state machine, waits the send-wait
time before each response, and ends Modbus frames after the 3.5-character silent interval
(1.75 ms above 19200 bit/s, as the Modbus RTU specification fixes). :class:`PtyPort` is the master
side of a pseudo-terminal with the pyserial subset the server uses; its writes never block: like an
RS-485 transmitter on a line nobody listens to, what the pty's buffer cannot take is dropped
(counted in :attr:`PtyPort.dropped_bytes`), so the meter keeps serving while no client reads.
"""

from __future__ import annotations

import fcntl
import os
import select
import struct
import termios
import time
import tty
from collections.abc import Callable
from typing import Protocol

from sensors.k3gn.core import ProtocolServer

FIXED_GAP_ABOVE_BAUD = 19200
FIXED_GAP_S = 1.75e-3


class SerialLike(Protocol):
    """The pyserial subset the server uses.

    Attributes
    ----------
    timeout : float or None
        Read timeout [s] (None: wait for ever); the server sets it.
    """

    timeout: float | None

    def read(self, size: int = 1) -> bytes:
        """Up to ``size`` bytes, waiting at most :attr:`timeout` for the first.

        Parameters
        ----------
        size : int
            Most bytes to return.

        Returns
        -------
        bytes
            What arrived (empty on a timeout).
        """
        ...

    def write(self, data: bytes) -> int | None:
        """Send ``data``.

        Parameters
        ----------
        data : bytes
            The bytes to send.

        Returns
        -------
        int or None
            Bytes written, if the port tells.
        """
        ...

    @property
    def in_waiting(self) -> int:
        """Bytes ready to read."""
        ...


def frame_gap_s(characters: float, baud: int, bits_per_character: int) -> float:
    """A silent interval of ``characters`` character times [s] (fixed 1.75 ms above 19200 bit/s).

    Parameters
    ----------
    characters : float
        The interval [characters], such as 3.5 for Modbus RTU.
    baud : int
        Bit rate [bit/s].
    bits_per_character : int
        Start, data, parity and stop bits of one character.

    Returns
    -------
    float
        The interval [s].
    """
    if baud > FIXED_GAP_ABOVE_BAUD:
        return FIXED_GAP_S
    return characters * bits_per_character / baud


class PtyPort:
    """Master side of a raw pseudo-terminal; clients open :attr:`device_path` with pyserial.

    Parameters
    ----------
    timeout : float
        Read timeout [s].

    Attributes
    ----------
    device_path : str
        The slave side's device path, for clients.
    timeout : float or None
        Read timeout [s]; the server may change it.
    dropped_bytes : int
        Bytes of responses dropped because nobody drained the pty.
    """

    def __init__(self, timeout: float = 0.005) -> None:
        self._master, self._slave = os.openpty()
        tty.setraw(self._slave)
        os.set_blocking(self._master, False)
        self.device_path = os.ttyname(self._slave)
        self.timeout: float | None = timeout
        #: bytes of responses dropped because nobody drained the pty
        self.dropped_bytes = 0

    def read(self, size: int = 1) -> bytes:
        """Up to ``size`` bytes, waiting at most :attr:`timeout` for the first.

        Parameters
        ----------
        size : int
            Most bytes to return.

        Returns
        -------
        bytes
            What arrived (empty on a timeout).
        """
        ready, _, _ = select.select([self._master], [], [], self.timeout)
        if not ready:
            return b""
        try:
            return os.read(self._master, size)
        except BlockingIOError:  # readable, then taken: nothing after all
            return b""

    def write(self, data: bytes) -> int:
        """Write what the pty takes now, without waiting; the rest is dropped.

        Parameters
        ----------
        data : bytes
            The bytes to send.

        Returns
        -------
        int
            Bytes written; the rest counts in :attr:`dropped_bytes`.
        """
        try:
            written = os.write(self._master, data)
        except BlockingIOError:
            written = 0
        self.dropped_bytes += len(data) - written
        return written

    @property
    def in_waiting(self) -> int:
        """Bytes ready to read."""
        raw = fcntl.ioctl(self._master, termios.FIONREAD, struct.pack("i", 0))
        return struct.unpack("i", raw)[0]

    def close(self) -> None:
        """Close both sides (idempotent)."""
        for fd in (self._master, self._slave):
            if fd >= 0:
                os.close(fd)
        self._master = self._slave = -1


class SerialServer:
    """Serve ``protocol`` on ``port``; ``on_tick(t_ns)`` is called with monotonic time every step.

    Parameters
    ----------
    port : SerialLike
        The serial port; its timeout is set from the frame gap (at most 5 ms).
    protocol : ProtocolServer
        The protocol state machine.
    baud : int
        Bit rate [bit/s], for the frame gap.
    bits_per_character : int
        Start, data, parity and stop bits of one character, for the frame gap.
    send_wait_s : float
        Delay before each response [s].
    on_tick : callable or None
        Called with ``time.monotonic_ns()`` every step; None for nothing.

    Attributes
    ----------
    gap_s : float or None
        The silent interval that ends a frame [s], None if frames end by content.
    """

    def __init__(
        self,
        port: SerialLike,
        protocol: ProtocolServer,
        *,
        baud: int,
        bits_per_character: int,
        send_wait_s: float,
        on_tick: Callable[[int], None] | None = None,
    ) -> None:
        self.port = port
        self.protocol = protocol
        self.send_wait_s = send_wait_s
        self.on_tick = on_tick
        gap = protocol.frame_gap_characters()
        self.gap_s = None if gap is None else frame_gap_s(gap, baud, bits_per_character)
        self._last_rx_s: float | None = None
        port.timeout = min(self.gap_s / 2, 0.005) if self.gap_s else 0.005

    def step(self) -> None:
        """Read what arrived (waiting at most the port timeout), answer, detect the frame gap."""
        data = self.port.read(max(1, self.port.in_waiting))
        now = time.monotonic()
        if self.on_tick is not None:
            self.on_tick(time.monotonic_ns())
        response = b""
        if data:
            self._last_rx_s = now
            response = self.protocol.feed(data)
        elif self.gap_s is not None and self._last_rx_s is not None and now - self._last_rx_s >= self.gap_s:
            self._last_rx_s = None
            response = self.protocol.silence()
        if response:
            time.sleep(self.send_wait_s)
            self.port.write(response)

    def serve_forever(self, stop: Callable[[], bool]) -> None:
        """Run :meth:`step` until ``stop()`` is true.

        Parameters
        ----------
        stop : callable
            Called before every step; true ends the loop.
        """
        while not stop():
            self.step()
