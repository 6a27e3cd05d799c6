"""Modbus RTU for the K3GN (instruments.md 1.10, sibling conventions [S]): codec and server side.

Function codes 03 (read holding registers), 06 (write single register: operation command at
register 0000h, high byte = command code, low byte = related information), 10h (write multiple
registers) and 08 (echoback, sub-function 0000h). Registers are 4-byte mode: each 32-bit variable
takes two registers, high word first, at :attr:`~sensors.k3gn.variables.Variable.modbus_register`.
CRC-16: init FFFFh, reflected polynomial A001h, low byte first. Unit 0 is a broadcast (processed,
never answered); a frame with a bad CRC gets no answer. Service errors are answered with an
exception response (function | 80h, exception code mapped from the response code by the config's
``modbus_exceptions``).

Frames end by the 3.5-character silent interval (:meth:`ModbusServer.silence`); a frame whose
length its function code fixes is answered as soon as it is complete. After a bad CRC, a line
error or an overlong frame, everything up to the next silent interval is discarded.
"""

from __future__ import annotations

from sensors.k3gn.codes import EndCode, ResponseCode
from sensors.k3gn.core import K3GNServices

READ_HOLDING = 0x03
WRITE_SINGLE = 0x06
DIAGNOSTICS = 0x08
WRITE_MULTIPLE = 0x10
ILLEGAL_FUNCTION, ILLEGAL_ADDRESS, ILLEGAL_VALUE = 0x01, 0x02, 0x03
MAX_FRAME = 256
OPERATION_REGISTER = 0x0000
ECHOBACK_SUBFUNCTION = 0x0000


def crc16(data: bytes) -> int:
    """Modbus CRC-16 of ``data`` (init FFFFh, reflected polynomial A001h).

    Parameters
    ----------
    data : bytes
        The bytes covered.

    Returns
    -------
    int
        The CRC, 0..FFFFh.
    """
    crc = 0xFFFF
    for byte in data:
        crc ^= byte
        for _ in range(8):
            crc = (crc >> 1) ^ 0xA001 if crc & 1 else crc >> 1
    return crc


def with_crc(pdu: bytes) -> bytes:
    """``pdu`` (address + function + data) followed by its CRC, low byte first.

    Parameters
    ----------
    pdu : bytes
        Address, function code and data.

    Returns
    -------
    bytes
        The frame with its CRC.
    """
    return pdu + crc16(pdu).to_bytes(2, "little")


def crc_ok(frame: bytes) -> bool:
    """Whether the last two bytes of ``frame`` are the CRC of the rest.

    Parameters
    ----------
    frame : bytes
        A frame with its CRC.

    Returns
    -------
    bool
        True if the CRC matches (and the frame has at least 4 bytes).
    """
    return len(frame) >= 4 and crc16(frame[:-2]) == int.from_bytes(frame[-2:], "little")


def encode_read_holding(unit: int, register: int, count: int) -> bytes:
    """Function 03 request for ``count`` registers from ``register``.

    Parameters
    ----------
    unit : int
        Unit address (0: broadcast).
    register : int
        First register.
    count : int
        Number of registers (two per 32-bit variable).

    Returns
    -------
    bytes
        The request frame with its CRC.
    """
    return with_crc(bytes([unit, READ_HOLDING]) + register.to_bytes(2, "big") + count.to_bytes(2, "big"))


def expected_length(frame: bytes) -> int | None:
    """Length of the request starting ``frame`` if its function code fixes it (None: not yet known).

    Parameters
    ----------
    frame : bytes
        The bytes received so far.

    Returns
    -------
    int or None
        The request's length [byte], or None.
    """
    if len(frame) < 2:
        return None
    if frame[1] in (READ_HOLDING, WRITE_SINGLE, DIAGNOSTICS):
        return 8
    if frame[1] == WRITE_MULTIPLE and len(frame) >= 7:
        return 9 + frame[6]
    return None


class ModbusServer:
    """The K3GN's Modbus RTU server: bytes in, response bytes out, no port involved.

    Parameters
    ----------
    services : K3GNServices
        The meter's services.
    unit : int
        The unit address it answers as, 1..99.

    Attributes
    ----------
    services : K3GNServices
        As given.
    unit : int
        As given.
    served : int
        Requests processed normally.
    rejected : dict of str to int
        The others by reason ('crc', 'too_short', 'too_long', 'line_error', 'exception').
    ignored : int
        Requests for other units.
    """

    def __init__(self, services: K3GNServices, unit: int) -> None:
        self.services = services
        self.unit = unit
        self.served = 0
        self.ignored = 0
        self.rejected: dict[str, int] = {}
        self._exceptions = {
            ResponseCode(code): exc for code, exc in services.config.modbus_exceptions.items()
        }
        self._buffer = bytearray()
        self._discarding = False

    def frame_gap_characters(self) -> float:
        """The RTU end-of-frame silence [characters].

        Returns
        -------
        float
            3.5 characters.
        """
        return 3.5

    def _reject(self, reason: str) -> None:
        self.rejected[reason] = self.rejected.get(reason, 0) + 1

    def line_error(self, code: EndCode) -> None:
        """A UART error in the frame in reception: the frame is discarded up to the next silence.

        Parameters
        ----------
        code : EndCode
            The UART's error (framing, parity or overrun); any of them discards the frame.
        """
        if self._buffer and not self._discarding:
            self._reject("line_error")
            self._discarding = True

    def feed(self, data: bytes) -> bytes:
        """Take received bytes; return the responses to requests completed by them.

        Parameters
        ----------
        data : bytes
            The bytes received.

        Returns
        -------
        bytes
            The responses to send (possibly empty).
        """
        if self._discarding:
            return b""
        self._buffer += data
        out = bytearray()
        while (length := expected_length(self._buffer)) is not None and len(self._buffer) >= length:
            frame = bytes(self._buffer[:length])
            del self._buffer[:length]
            out += self._frame(frame)
            if self._discarding:
                break
        if len(self._buffer) > MAX_FRAME:
            self._reject("too_long")
            self._discarding = True
        return bytes(out)

    def silence(self) -> bytes:
        """End of frame: whatever is buffered is one frame; reception starts afresh.

        Returns
        -------
        bytes
            The response to that frame (possibly empty).
        """
        frame = bytes(self._buffer)
        self._buffer.clear()
        response = b"" if self._discarding or not frame else self._frame(frame)
        self._discarding = False
        return response

    def _frame(self, frame: bytes) -> bytes:
        if len(frame) < 4:
            self._reject("too_short")
            return b""
        if not crc_ok(frame):
            self._reject("crc")
            self._discarding = True
            return b""
        unit = frame[0]
        if unit not in (self.unit, 0):
            self.ignored += 1
            return b""
        if not self.services.online:
            return b""
        reply = self._request(frame[1], frame[2:-2])
        if reply is not None and reply[0] & 0x80:
            self._reject("exception")
        else:
            self.served += 1
        return b"" if unit == 0 or reply is None else with_crc(bytes([self.unit]) + reply)

    def _exception(self, function: int, code: ResponseCode | int) -> bytes:
        exc = code if isinstance(code, int) else self._exceptions.get(code, ILLEGAL_VALUE)
        return bytes([function | 0x80, exc])

    def _request(self, function: int, data: bytes) -> bytes | None:
        if function == READ_HOLDING:
            return self._read(data) if len(data) == 4 else self._exception(function, ILLEGAL_VALUE)
        if function == WRITE_SINGLE:
            return self._write_single(data) if len(data) == 4 else self._exception(function, ILLEGAL_VALUE)
        if function == WRITE_MULTIPLE:
            return self._write_multiple(data)
        if function == DIAGNOSTICS:
            if len(data) != 4 or int.from_bytes(data[:2], "big") != ECHOBACK_SUBFUNCTION:
                return self._exception(function, ILLEGAL_VALUE)
            return bytes([function]) + data
        return self._exception(function & 0x7F, ILLEGAL_FUNCTION)

    def _element(self, register: int, count: int) -> tuple[int, int, int] | None:
        """(type, address, elements) for a 4-byte-mode register span, None if not aligned."""
        var = self.services.variables.at_register(register)
        if var is None or count % 2:
            return None
        return var.var_type, var.address, count // 2

    def _read(self, data: bytes) -> bytes:
        register, count = int.from_bytes(data[:2], "big"), int.from_bytes(data[2:], "big")
        span = self._element(register, count)
        if span is None:
            return self._exception(READ_HOLDING, ILLEGAL_ADDRESS)
        code, values = self.services.read(span[0], span[1], 0, span[2])
        if code is not ResponseCode.NORMAL:
            return self._exception(READ_HOLDING, code)
        payload = b"".join(v.to_bytes(4, "big") for v in values)
        return bytes([READ_HOLDING, len(payload)]) + payload

    def _write_single(self, data: bytes) -> bytes | None:
        if int.from_bytes(data[:2], "big") != OPERATION_REGISTER:
            return self._exception(WRITE_SINGLE, ILLEGAL_ADDRESS)
        code = self.services.operate(data[2], data[3])
        if code is None:
            return None
        if code is not ResponseCode.NORMAL:
            return self._exception(WRITE_SINGLE, code)
        return bytes([WRITE_SINGLE]) + data

    def _write_multiple(self, data: bytes) -> bytes:
        if len(data) < 5 or data[4] != len(data) - 5:
            return self._exception(WRITE_MULTIPLE, ILLEGAL_VALUE)
        register, count = int.from_bytes(data[:2], "big"), int.from_bytes(data[2:4], "big")
        span = self._element(register, count)
        if span is None:
            return self._exception(WRITE_MULTIPLE, ILLEGAL_ADDRESS)
        payload = data[5:]
        raw = [int.from_bytes(payload[i : i + 4], "big") for i in range(0, len(payload), 4)]
        code = self.services.write(span[0], span[1], 0, span[2], raw if len(payload) == 2 * count else None)
        if code is not ResponseCode.NORMAL:
            return self._exception(WRITE_MULTIPLE, code)
        return bytes([WRITE_MULTIPLE]) + data[:4]
