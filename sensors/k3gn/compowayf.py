"""Omron CompoWay/F: frame codec and the K3GN's server side as a byte-stream state machine.

Frames (instruments.md 1.5, [V]):

``command  = STX node(2) sub-address(2) SID(1) MRC(2) SRC(2) data ETX BCC``
``response = STX node(2) sub-address(2) end-code(2) [MRC(2) SRC(2) response-code(4) data] ETX BCC``

BCC is the XOR of every byte after STX up to and including ETX; it can itself be 02h or 03h, so
exactly one byte after ETX is read as BCC. Node "XX" is a broadcast (processed, never answered); a
node outside 00-99 or another node's number gets no reply; a new STX mid-frame restarts reception;
a frame without ETX or BCC gets no reply. End codes other than 00 and 0F carry no MRC/SRC/data.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import reduce
from operator import xor

from sensors.k3gn.codes import LINE_ERRORS, EndCode, ResponseCode
from sensors.k3gn.core import K3GNServices
from sensors.k3gn.variables import element_width

STX, ETX = 0x02, 0x03
BROADCAST = "XX"
HEX_DIGITS = frozenset("0123456789ABCDEF")
ECHOBACK_MAX = 200

READ_VARIABLE = "0101"
WRITE_VARIABLE = "0102"
MACHINE_ATTRIBUTES = "0503"
CONTROLLER_STATUS = "0601"
ECHOBACK = "0801"
OPERATION_COMMAND = "3005"


class FrameError(ValueError):
    """A received frame that cannot be taken; ``kind`` is 'bcc' or 'garbage'.

    Parameters
    ----------
    kind : str
        'bcc' for a wrong BCC, 'garbage' for anything not shaped like a response.
    message : str
        The error message.

    Attributes
    ----------
    kind : str
        As given.
    """

    def __init__(self, kind: str, message: str) -> None:
        super().__init__(message)
        self.kind = kind


def bcc(data: bytes) -> int:
    """Block check character: XOR of ``data`` (node ... ETX).

    Parameters
    ----------
    data : bytes
        The bytes after STX up to and including ETX.

    Returns
    -------
    int
        The BCC byte, 0..255.
    """
    return reduce(xor, data, 0)


def _frame(text: str) -> bytes:
    body = text.encode("ascii") + bytes([ETX])
    return bytes([STX]) + body + bytes([bcc(body)])


def encode_command(node: int | str, mrc_src: str, data: str = "", sub_address: str = "00") -> bytes:
    """A command frame; ``node`` 0..99 or "XX" (broadcast), ``mrc_src`` such as "0101".

    Parameters
    ----------
    node : int or str
        Node number 0..99, or "XX" (broadcast).
    mrc_src : str
        Main and sub request codes, 4 hex characters such as "0101".
    data : str
        The command's data characters.
    sub_address : str
        2 characters; the K3GN takes only "00".

    Returns
    -------
    bytes
        ``STX node sub-address SID MRC SRC data ETX BCC`` (SID "0").
    """
    node_text = node if isinstance(node, str) else f"{node:02d}"
    return _frame(f"{node_text}{sub_address}0{mrc_src}{data}")


def encode_read(node: int | str, var_type: int, address: int, count: int) -> bytes:
    """01 01 read-variable-area command for ``count`` elements from (type, address).

    Parameters
    ----------
    node : int or str
        Node number 0..99, or "XX" (broadcast).
    var_type : int
        CompoWay/F variable type, such as 0xC0.
    address : int
        First element's address, 0..0xFFFF.
    count : int
        Number of elements.

    Returns
    -------
    bytes
        The command frame (bit position 00).
    """
    return encode_command(node, READ_VARIABLE, f"{var_type:02X}{address:04X}00{count:04X}")


def encode_response(
    node: str, end_code: str, mrc_src: str = "", response_code: str = "", data: str = ""
) -> bytes:
    """A response frame; for end codes other than 00/0F only node, sub-address and end code.

    Parameters
    ----------
    node : str
        The responding node, 2 characters.
    end_code : str
        End code, 2 characters (an :class:`~sensors.k3gn.codes.EndCode`).
    mrc_src : str
        Main and sub request codes of the command answered (end codes 00/0F only).
    response_code : str
        Response code, 4 characters (end codes 00/0F only).
    data : str
        The response's data characters (end codes 00/0F only).

    Returns
    -------
    bytes
        ``STX node 00 end-code [MRC SRC response-code data] ETX BCC``.
    """
    if end_code not in (EndCode.NORMAL, EndCode.COMMAND):
        return _frame(f"{node}00{end_code}")
    return _frame(f"{node}00{end_code}{mrc_src}{response_code}{data}")


@dataclass(frozen=True)
class CompowayFResponse:
    """A decoded response; ``mrc_src`` and ``response_code`` are empty for frame-level end codes.

    Parameters
    ----------
    node : str
        The responding node, 2 characters.
    sub_address : str
        Sub-address, 2 characters.
    end_code : str
        End code, 2 characters.
    mrc_src : str
        Main and sub request codes, 4 characters, or empty.
    response_code : str
        Response code, 4 characters, or empty.
    data : str
        The data characters, or empty.
    """

    node: str
    sub_address: str
    end_code: str
    mrc_src: str
    response_code: str
    data: str


def decode_response(frame: bytes) -> CompowayFResponse:
    """Decode one complete response frame ``STX ... ETX BCC``.

    Parameters
    ----------
    frame : bytes
        The frame, STX to BCC.

    Returns
    -------
    CompowayFResponse
        Its fields as text.

    Raises
    ------
    FrameError
        kind 'bcc' for a wrong BCC, 'garbage' for anything not shaped like a response.
    """
    if len(frame) < 8 or frame[0] != STX or frame[-2] != ETX:
        raise FrameError("garbage", f"not a CompoWay/F frame: {frame!r}")
    if bcc(frame[1:-1]) != frame[-1]:
        raise FrameError("bcc", f"BCC {frame[-1]:02X}h, expected {bcc(frame[1:-1]):02X}h")
    try:
        text = frame[1:-2].decode("ascii")
    except UnicodeDecodeError:
        raise FrameError("garbage", f"non-ASCII response: {frame!r}") from None
    node, sub, end, rest = text[:2], text[2:4], text[4:6], text[6:]
    if end not in (EndCode.NORMAL, EndCode.COMMAND):
        if rest or end not in set(EndCode):
            raise FrameError("garbage", f"malformed error response: {frame!r}")
        return CompowayFResponse(node, sub, end, "", "", "")
    if len(rest) < 8 or not set(rest[:8]) <= HEX_DIGITS:
        raise FrameError("garbage", f"response without MRC/SRC and response code: {frame!r}")
    return CompowayFResponse(node, sub, end, rest[:4], rest[4:8], rest[8:])


class CompowayFServer:
    """The K3GN's CompoWay/F server: bytes in, response bytes out, no port involved.

    Parameters
    ----------
    services : K3GNServices
        The meter's services.
    unit : int
        The node number it answers as, 0..99.

    Attributes
    ----------
    services : K3GNServices
        As given.
    node : str
        The node number as 2 characters.
    served : int
        Frames processed normally.
    rejected : dict of str to int
        The others by reason: end-code names such as 'bcc' or 'format', 'command' for 0F, and
        'node', 'restarted' for frames that get no reply.
    ignored : int
        Frames for other nodes.
    """

    def __init__(self, services: K3GNServices, unit: int) -> None:
        self.services = services
        self.node = f"{unit:02d}"
        self.served = 0
        self.ignored = 0
        self.rejected: dict[str, int] = {}
        self._buffer_limit = services.config.identity.buffer_size
        self._state = "idle"
        self._text = bytearray()
        self._length = 0
        self._line_errors: set[EndCode] = set()

    def frame_gap_characters(self) -> float | None:
        """None: CompoWay/F frames end by content (ETX + BCC), not by a silent interval.

        Returns
        -------
        None
            Always.
        """
        return None

    def silence(self) -> bytes:
        """No effect: an unfinished frame waits for its ETX or a new STX.

        Returns
        -------
        bytes
            Always empty.
        """
        return b""

    def line_error(self, code: EndCode) -> None:
        """The UART flagged a framing, parity or overrun error on a byte of the frame in reception.

        Parameters
        ----------
        code : EndCode
            ``EndCode.FRAMING``, ``PARITY`` or ``OVERRUN``; ignored outside a frame.
        """
        if self._state != "idle":
            self._line_errors.add(code)

    def _reject(self, reason: str) -> None:
        self.rejected[reason] = self.rejected.get(reason, 0) + 1

    def feed(self, data: bytes) -> bytes:
        """Take received bytes; return the responses to send.

        Parameters
        ----------
        data : bytes
            The bytes received, any part of one or more frames.

        Returns
        -------
        bytes
            The response frames to send (possibly empty).
        """
        out = bytearray()
        for byte in data:
            if byte == STX and self._state != "bcc":
                if self._state == "text":
                    self._reject("restarted")
                self._state, self._length = "text", 1
                self._text.clear()
                self._line_errors.clear()
            elif self._state == "text":
                self._length += 1
                if byte == ETX:
                    self._state = "bcc"
                elif len(self._text) < self._buffer_limit:
                    self._text.append(byte)
            elif self._state == "bcc":
                self._state = "idle"
                out += self._process(bytes(self._text), byte, self._length + 1)
        return bytes(out)

    def _process(self, text: bytes, check: int, length: int) -> bytes:
        node = text[:2].decode("latin-1")
        if node != BROADCAST and not (len(node) == 2 and node.isdecimal() and node.isascii()):
            self._reject("node")
            return b""
        if node not in (self.node, BROADCAST):
            self.ignored += 1
            return b""
        if not self.services.online:
            return b""
        end, response = self._answer(text, check, length)
        if end is EndCode.NORMAL:
            self.served += 1
        else:
            self._reject("command" if end is EndCode.COMMAND else end.name.lower())
        return b"" if node == BROADCAST or response is None else response

    def _answer(self, text: bytes, check: int, length: int) -> tuple[EndCode, bytes | None]:
        for code in LINE_ERRORS:
            if code in self._line_errors:
                return code, encode_response(self.node, code)
        if length > self._buffer_limit:
            return EndCode.FRAME_TOO_LONG, encode_response(self.node, EndCode.FRAME_TOO_LONG)
        if bcc(text + bytes([ETX])) != check:
            return EndCode.BCC, encode_response(self.node, EndCode.BCC)
        if text[2:4] != b"00":
            return EndCode.SUB_ADDRESS, encode_response(self.node, EndCode.SUB_ADDRESS)
        body = text[4:].decode("latin-1")
        sid, mrc_src, data = body[:1], body[1:5], body[5:]
        well_formed = sid == "0" and len(mrc_src) == 4 and set(mrc_src) <= HEX_DIGITS
        if mrc_src == ECHOBACK:
            well_formed = well_formed and all(0x20 <= ord(ch) <= 0x7E for ch in data)
        elif not set(data) <= HEX_DIGITS:
            well_formed = False
        if not well_formed:
            return EndCode.FORMAT, encode_response(self.node, EndCode.FORMAT)
        result = self._service(mrc_src, data)
        if result is None:
            return EndCode.NORMAL, None
        response, reply = result
        end = EndCode.NORMAL if response is ResponseCode.NORMAL else EndCode.COMMAND
        return end, encode_response(self.node, end, mrc_src, response, reply if end is EndCode.NORMAL else "")

    def _service(self, mrc_src: str, data: str) -> tuple[ResponseCode, str] | None:
        services = self.services
        if mrc_src == READ_VARIABLE:
            if len(data) != 12:
                return (ResponseCode.TOO_LONG if len(data) > 12 else ResponseCode.TOO_SHORT), ""
            var_type = int(data[:2], 16)
            code, values = services.read(var_type, int(data[2:6], 16), int(data[6:8], 16), int(data[8:], 16))
            width = element_width(var_type)
            return code, "".join(f"{v:0{width}X}" for v in values)
        if mrc_src == WRITE_VARIABLE:
            if len(data) < 12:
                return ResponseCode.TOO_SHORT, ""
            var_type, payload = int(data[:2], 16), data[12:]
            width = element_width(var_type) or 8
            raw = (
                None
                if len(payload) % width
                else [int(payload[i : i + width], 16) for i in range(0, len(payload), width)]
            )
            code = services.write(var_type, int(data[2:6], 16), int(data[6:8], 16), int(data[8:12], 16), raw)
            return code, ""
        if mrc_src == OPERATION_COMMAND:
            if len(data) != 4:
                return (ResponseCode.TOO_LONG if len(data) > 4 else ResponseCode.TOO_SHORT), ""
            operated = services.operate(int(data[:2], 16), int(data[2:], 16))
            return None if operated is None else (operated, "")
        if mrc_src in (MACHINE_ATTRIBUTES, CONTROLLER_STATUS):
            if data:
                return ResponseCode.TOO_LONG, ""
            if mrc_src == MACHINE_ATTRIBUTES:
                model, buffer_size = services.machine_attributes()
                return ResponseCode.NORMAL, f"{model}{buffer_size:04X}"
            state, info = services.controller_status()
            return ResponseCode.NORMAL, f"{state:02X}{info:02X}"
        if mrc_src == ECHOBACK:
            return (ResponseCode.TOO_LONG, "") if len(data) > ECHOBACK_MAX else (ResponseCode.NORMAL, data)
        return ResponseCode.UNSUPPORTED, ""
