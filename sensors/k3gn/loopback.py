"""An in-memory serial port wired to a K3GN protocol server, with injectable faults.

The server answers at once, so a client (the gateway) runs the real protocol bytes in fast mode
without any port or delay. Faults (:meth:`LoopbackPort.inject`):

- ``"drop"``: the request is served but the response is lost (the client times out);
- ``"stall"``: the meter hangs: requests are swallowed unprocessed;
- ``"garbage"``: the response is replaced by as many random bytes without STX/ETX (line noise);
- ``"corrupt"``: one bit of the response's third-last byte flips (BCC or CRC error);
- ``"line_error"``: the request arrives with a parity error on its last byte;
- ``"vanish"``: the port is gone (USB adapter unplugged): every call raises ``SerialException``.
"""

from __future__ import annotations

import numpy as np
import serial

from sensors.faults import switch_fault
from sensors.k3gn.codes import EndCode
from sensors.k3gn.core import ProtocolServer

FAULTS = ("drop", "stall", "garbage", "corrupt", "line_error", "vanish")
NOISE_LOW, NOISE_HIGH = 0x04, 0x100  # random noise bytes avoid STX (02h) and ETX (03h)


class LoopbackPort:
    """pyserial subset (write, read, timeout, in_waiting, reset_input_buffer, close, is_open).

    Parameters
    ----------
    server : ProtocolServer
        The protocol server that answers.
    rng : numpy.random.Generator or None
        Source of the ``"garbage"`` bytes; None for ``default_rng(0)``.
    timeout : float or None
        pyserial's read timeout [s]; kept for clients, a read never waits.

    Attributes
    ----------
    server : ProtocolServer
        As given.
    rng : numpy.random.Generator
        Source of the ``"garbage"`` bytes.
    timeout : float or None
        As given.
    is_open : bool
        False once closed.
    """

    def __init__(
        self, server: ProtocolServer, rng: np.random.Generator | None = None, timeout: float | None = 0.05
    ) -> None:
        self.server = server
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self.timeout = timeout
        self.is_open = True
        self._rx = bytearray()
        self._faults: set[str] = set()

    def inject(self, fault: str, active: bool) -> None:
        """Switch a fault on or off (see the module docstring).

        Parameters
        ----------
        fault : str
            One of "drop", "stall", "garbage", "corrupt", "line_error", "vanish".
        active : bool
            True to switch it on, False to switch it off.

        Raises
        ------
        model.errors.ParameterError
            For any other fault name.
        """
        switch_fault(self._faults, fault, active, FAULTS, "k3gn port")

    def _check(self) -> None:
        if "vanish" in self._faults:
            raise serial.SerialException("loopback: device disconnected")
        if not self.is_open:
            raise serial.PortNotOpenError()

    def write(self, data: bytes) -> int:
        """Send ``data`` to the server; its response becomes readable at once.

        Parameters
        ----------
        data : bytes
            The request bytes.

        Returns
        -------
        int
            ``len(data)``: the port takes everything.

        Raises
        ------
        serial.SerialException
            While the ``"vanish"`` fault is on, or the port is closed (``PortNotOpenError``).
        """
        self._check()
        if "stall" in self._faults:
            return len(data)
        if "line_error" in self._faults and data:
            response = self.server.feed(data[:-1])
            self.server.line_error(EndCode.PARITY)
            response += self.server.feed(data[-1:])
        else:
            response = self.server.feed(data)
        if self.server.frame_gap_characters() is not None:
            response += self.server.silence()
        self._rx += self._apply_faults(response)
        return len(data)

    def _apply_faults(self, response: bytes) -> bytes:
        if not response or "drop" in self._faults:
            return b""
        if "garbage" in self._faults:
            return self.rng.integers(NOISE_LOW, NOISE_HIGH, size=len(response), dtype=np.uint8).tobytes()
        if "corrupt" in self._faults and len(response) >= 3:
            flipped = bytearray(response)
            flipped[-3] ^= 0x01
            return bytes(flipped)
        return response

    def read(self, size: int = 1) -> bytes:
        """Up to ``size`` bytes of what the server sent (never waits: nothing more will come).

        Parameters
        ----------
        size : int
            Most bytes to return.

        Returns
        -------
        bytes
            What was waiting, at most ``size`` bytes (possibly empty).

        Raises
        ------
        serial.SerialException
            While the ``"vanish"`` fault is on, or the port is closed (``PortNotOpenError``).
        """
        self._check()
        data = bytes(self._rx[:size])
        del self._rx[:size]
        return data

    @property
    def in_waiting(self) -> int:
        """Bytes ready to read."""
        self._check()
        return len(self._rx)

    def reset_input_buffer(self) -> None:
        """Drop unread bytes."""
        self._check()
        self._rx.clear()

    def close(self) -> None:
        """Close the port (idempotent)."""
        self.is_open = False
