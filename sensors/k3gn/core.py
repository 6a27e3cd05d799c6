"""The protocol core: the K3GN's services on the meter, shared by CompoWay/F and Modbus RTU.

Framing, length and character checks belong to the protocol modules; this core checks what a
service checks, in the response-code priority of instruments.md 1.9 (area/type, start address, end
address, element count, response length, parameter, read-only, operation), and keeps the comms
state: communications writing on/off, setting area 0/1, bank.
"""

from __future__ import annotations

from typing import Protocol

from sensors.k3gn.codes import EndCode, ResponseCode
from sensors.k3gn.meter import K3GNMeter
from sensors.k3gn.variables import Variable, element_width


class ProtocolServer(Protocol):
    """A server side of one protocol as a byte-stream state machine.

    Attributes
    ----------
    served : int
        Frames processed normally.
    rejected : dict of str to int
        The other frames, counted by reason.
    """

    served: int
    rejected: dict[str, int]

    def feed(self, data: bytes) -> bytes:
        """Take received bytes, return the response bytes to send (possibly empty).

        Parameters
        ----------
        data : bytes
            The bytes received.

        Returns
        -------
        bytes
            The response bytes to send (possibly empty).
        """
        ...

    def silence(self) -> bytes:
        """The line has been silent for the protocol's frame gap; return any response to send.

        Returns
        -------
        bytes
            The response bytes to send (possibly empty).
        """
        ...

    def frame_gap_characters(self) -> float | None:
        """Silent interval that ends a frame [characters], or None if frames end by content.

        Returns
        -------
        float or None
            The interval [characters], or None.
        """
        ...

    def line_error(self, code: EndCode) -> None:
        """The UART flagged a framing, parity or overrun error in the frame in reception.

        Parameters
        ----------
        code : EndCode
            ``EndCode.FRAMING``, ``PARITY`` or ``OVERRUN``.
        """
        ...


def to_unsigned(value: int, width: int) -> int:
    """``value`` as two's complement in ``width`` hex characters.

    Parameters
    ----------
    value : int
        A signed integer.
    width : int
        Width [hex characters].

    Returns
    -------
    int
        The unsigned raw value.
    """
    return value & ((1 << (4 * width)) - 1)


def to_signed(raw: int, width: int) -> int:
    """Two's complement ``raw`` of ``width`` hex characters as a signed integer.

    Parameters
    ----------
    raw : int
        The unsigned raw value.
    width : int
        Width [hex characters].

    Returns
    -------
    int
        The signed integer.
    """
    bits = 4 * width
    return raw - (1 << bits) if raw >> (bits - 1) else raw


class K3GNServices:
    """Services of the K3GN on one :class:`~sensors.k3gn.meter.K3GNMeter`.

    Parameters
    ----------
    meter : K3GNMeter
        The meter served.

    Attributes
    ----------
    meter : K3GNMeter
        As given.
    config : K3GNConfig
        The meter's configuration.
    variables : VariableMap
        Its variable map.
    comms_writing : bool
        Whether communications writing is on.
    setting_area : int
        Setting area, 0 or 1.
    bank : int
        Bank selected, 0..7 (stored only).
    """

    def __init__(self, meter: K3GNMeter) -> None:
        self.meter = meter
        self.config = meter.config
        self.variables = meter.config.variable_map
        self.comms_writing = False
        self.setting_area = 0
        self.bank = 0
        self._commands = {code: name for name, code in self.config.operation_commands.items()}

    @property
    def online(self) -> bool:
        """Whether the meter answers at all."""
        return self.meter.online

    def _span(self, var_type: int, start: int, count: int) -> tuple[ResponseCode, list[Variable | None]]:
        if not self.variables.has_type(var_type):
            return ResponseCode.AREA_TYPE, []
        if self.variables.at(var_type, start) is None:
            return ResponseCode.START_ADDRESS, []
        end = start + count - 1
        if end < start or end > 0xFFFF or self.variables.at(var_type, end) is None:
            return ResponseCode.END_ADDRESS, []
        return ResponseCode.NORMAL, [self.variables.at(var_type, a) for a in range(start, end + 1)]

    def read(
        self, var_type: int, start: int, bit_position: int, count: int
    ) -> tuple[ResponseCode, list[int]]:
        """Read ``count`` elements from (type, start): response code and unsigned raw values.

        Addresses between mapped variables read as 0.

        Parameters
        ----------
        var_type : int
            CompoWay/F variable type.
        start : int
            First element's address.
        bit_position : int
            Bit position; only 0 is accepted.
        count : int
            Number of elements.

        Returns
        -------
        code : ResponseCode
            The response code, in the priority of instruments.md 1.9.
        values : list of int
            The unsigned raw values, empty unless ``code`` is NORMAL.
        """
        code, span = self._span(var_type, start, count)
        if code is not ResponseCode.NORMAL:
            return code, []
        if count > self.config.comms.max_read_elements:
            return ResponseCode.RESPONSE_TOO_LONG, []
        if bit_position != 0:
            return ResponseCode.PARAMETER, []
        width = element_width(var_type)
        assert width is not None  # _span found the type mapped, and every mapped type has a width
        values = [0 if var is None else self.meter.read_variable(var.name) for var in span]
        return ResponseCode.NORMAL, [to_unsigned(v, width) for v in values]

    def write(
        self, var_type: int, start: int, bit_position: int, count: int, raw_values: list[int] | None
    ) -> ResponseCode:
        """Write unsigned raw values from (type, start); ``raw_values`` None: data not whole elements.

        Parameters
        ----------
        var_type : int
            CompoWay/F variable type.
        start : int
            First element's address.
        bit_position : int
            Bit position; only 0 is accepted.
        count : int
            Number of elements.
        raw_values : list of int or None
            The unsigned raw values, or None when the data are not whole elements.

        Returns
        -------
        ResponseCode
            NORMAL when written, else the first failed check's code.
        """
        if count > self.config.comms.max_write_elements:
            return ResponseCode.TOO_LONG
        code, span = self._span(var_type, start, count)
        if code is not ResponseCode.NORMAL:
            return code
        if raw_values is None or len(raw_values) != count:
            return ResponseCode.COUNT_MISMATCH
        width = element_width(var_type)
        assert width is not None  # _span found the type mapped, and every mapped type has a width
        values = [to_signed(raw, width) for raw in raw_values]
        if bit_position != 0 or any(
            var is not None and var.writable and not self.meter.setting_in_range(var.name, value)
            for var, value in zip(span, values, strict=True)
        ):
            return ResponseCode.PARAMETER
        writable = [var for var in span if var is not None and var.writable]
        if len(writable) != len(span):
            return ResponseCode.READ_ONLY
        if not self.comms_writing or any(var.area > self.setting_area for var in writable):
            return ResponseCode.OPERATION
        for var, value in zip(writable, values, strict=True):
            self.meter.write_variable(var.name, value)
        return ResponseCode.NORMAL

    def operate(self, command: int, info: int) -> ResponseCode | None:
        """Operation command ``command`` with related information ``info``; None: no reply.

        Parameters
        ----------
        command : int
            Command code (``[operation_commands]``).
        info : int
            Related information.

        Returns
        -------
        ResponseCode or None
            The response code, or None for a software reset (no reply).
        """
        name = self._commands.get(command)
        if name is None:
            return ResponseCode.PARAMETER
        allowed = {"communications_writing": (0, 1), "bank_select": tuple(range(8))}.get(name, (0,))
        if info not in allowed:
            return ResponseCode.PARAMETER
        if name == "communications_writing":
            self.comms_writing = info == 1
            return ResponseCode.NORMAL
        if not self.comms_writing or (name == "initialise_settings" and self.setting_area != 1):
            return ResponseCode.OPERATION
        if name == "software_reset":
            self.meter.restart()
            self.comms_writing, self.setting_area = False, 0
            return None
        if name == "reset":
            self.meter.reset_hold()
        elif name == "bank_select":
            self.bank = info
        elif name == "move_to_setting_area_1":
            self.setting_area = 1
            self.meter.held = True
        else:
            self.meter.initialise_settings()
        return ResponseCode.NORMAL

    def machine_attributes(self) -> tuple[str, int]:
        """Model string (10 characters, space-padded) and buffer size [byte].

        Returns
        -------
        model : str
            The model string, space-padded to 10 characters.
        buffer_size : int
            Buffer size [byte].
        """
        ident = self.config.identity
        return ident.model.ljust(10), ident.buffer_size

    def controller_status(self) -> tuple[int, int]:
        """Operating state (0 running, 1 stopped: measurement held in setting area 1), related info.

        Returns
        -------
        state : int
            0 running, 1 stopped (measurement held in setting area 1).
        info : int
            Related information: the meter's error bits (low byte).
        """
        return (1 if self.meter.held else 0), self.meter.error_bits & 0xFF
