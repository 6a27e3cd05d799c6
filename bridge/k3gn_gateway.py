"""The K3GN serial gateway: polls the panel meter over CompoWay/F or Modbus RTU with pyserial.

Each :meth:`K3GNGateway.poll` reads the status word and the present value in one read (C0/0001
and C0/0002 in the shipped map), plus the decimal point once after every (re)connect, and returns a
:class:`K3GNReading` whose fields are the signals of DBC message K3GNDisplay. On an error the last
good values are kept and ``comms_status`` names the cause (DBC VAL_ table); after
``stale_after_polls`` failed polls in a row the status reads Stale instead. A vanished port is
closed and reopened through ``port_factory`` on the next poll. The gateway returns readings; the
rig encodes and sends them.
"""

from __future__ import annotations

import contextlib
import dataclasses
import termios
from collections.abc import Callable
from dataclasses import dataclass
from enum import IntEnum
from typing import Any

import serial

from bridge.dbc import signal_modulus, value_table
from model.errors import ParameterError
from sensors.k3gn import compowayf, modbus
from sensors.k3gn.config import PROTOCOLS, K3GNConfig, load_config
from sensors.k3gn.core import to_signed
from sensors.k3gn.variables import Variable, element_width

#: where the K3GNGatewayStats counters wrap (their DBC signal widths)
DBC_POLLS_MODULO = signal_modulus("K3GNGatewayStats", "Polls")
DBC_RECONNECTS_MODULO = signal_modulus("K3GNGatewayStats", "Reconnects")

CommsStatus = IntEnum("CommsStatus", value_table("K3GNDisplay", "CommsStatus"))
CommsStatus.__doc__ = """Result of a poll: the DBC value table of K3GNDisplay.CommsStatus.

Members OK, TIMEOUT ... PORT_LOST, STALE, named from the table's texts in UPPER_SNAKE case.

Parameters
----------
value : int
    The DBC value, such as 1 (TIMEOUT).
"""


@dataclass(frozen=True)
class K3GNReading:
    """Signals of DBC message K3GNDisplay (without Counter).

    Parameters
    ----------
    present_value : int
        PresentValue: the display as an integer without the decimal point.
    decimal_point : int
        DecimalPoint: digits after the decimal point.
    comp_h : int
        CompH: comparator output H, 0 or 1.
    comp_pass : int
        CompPass: comparator output PASS, 0 or 1.
    comp_l : int
        CompL: comparator output L, 0 or 1.
    comms_status : int
        CommsStatus: result of the last poll (a :data:`CommsStatus` value).
    meter_status : int
        MeterStatus: bit 0 no measurement, bit 1 outside display range, bit 2 input error.
    """

    present_value: int
    decimal_point: int
    comp_h: int
    comp_pass: int
    comp_l: int
    comms_status: int
    meter_status: int


@dataclass(frozen=True)
class K3GNGatewayStats:
    """Signals of DBC message K3GNGatewayStats (without Counter), wrapped to their widths.

    Parameters
    ----------
    polls : int
        Polls: polls since start, modulo 2^16.
    timeouts : int
        Timeouts: polls that timed out, modulo 2^16.
    protocol_errors : int
        ProtocolErrors: polls with a checksum, end-code, response-code or garbage error, modulo 2^16.
    reconnects : int
        Reconnects: ports reopened, modulo 2^8.
    """

    polls: int
    timeouts: int
    protocol_errors: int
    reconnects: int


#: what a port that has gone away raises (a vanished pty makes termios fail with EIO)
_PORT_FAILURES = (serial.SerialException, OSError, termios.error)


class _PollError(Exception):
    def __init__(self, status: CommsStatus) -> None:
        super().__init__(status.name)
        self.status = status


class K3GNGateway:
    """Polling client of one K3GN on ``port`` (anything with the pyserial read/write subset).

    Parameters
    ----------
    port : Any
        The open port (pyserial ``read``, ``write``, ``timeout``, ``reset_input_buffer``, ``close``).
    protocol : str
        'compoway' or 'modbus'.
    unit : int
        The meter's unit number, 0..99.
    timeout_s : float
        Read timeout set on the port [s], > 0.
    port_factory : callable or None
        Opens a new port after the old one has gone away; None: no reconnect.
    config : K3GNConfig or None
        The meter's configuration (variable map, status bits); None for the shipped one.
    stale_after_polls : int
        Failed polls in a row after which the status reads Stale.

    Attributes
    ----------
    config : K3GNConfig
        The meter's configuration.
    protocol : str
        As given.
    unit : int
        As given.
    timeout_s : float
        As given.
    port_factory : callable or None
        As given.
    stale_after_polls : int
        As given.

    Raises
    ------
    model.errors.ParameterError
        For an unknown protocol, a unit outside 0..99, a timeout not > 0, or a variable map whose
        status and present value differ in type.
    """

    def __init__(
        self,
        port: Any,
        protocol: str = "compoway",
        unit: int = 1,
        timeout_s: float = 0.05,
        *,
        port_factory: Callable[[], Any] | None = None,
        config: K3GNConfig | None = None,
        stale_after_polls: int = 10,
    ) -> None:
        if protocol not in PROTOCOLS:
            raise ParameterError(
                f"k3gn gateway: protocol = {protocol!r} (expected one of {', '.join(PROTOCOLS)})"
            )
        if not 0 <= unit <= 99:
            raise ParameterError(f"k3gn gateway: unit = {unit!r} (expected 0..99)")
        if not timeout_s > 0:
            raise ParameterError(f"k3gn gateway: timeout_s = {timeout_s!r} (expected > 0)")
        self.config = config if config is not None else load_config()
        self.protocol, self.unit, self.timeout_s = protocol, unit, timeout_s
        self.port_factory = port_factory
        self.stale_after_polls = stale_after_polls
        self._port: Any = None
        self._attach(port)
        variables = self.config.variable_map
        self._status_var = variables.by_name("status")
        self._pv_var = variables.by_name("present_value")
        self._dp_var = variables.by_name("decimal_point")
        if self._status_var.var_type != self._pv_var.var_type:
            raise ParameterError("k3gn gateway: status and present_value must share a variable type")
        self._decimal_point: int | None = None
        self._last = K3GNReading(0, 0, 0, 0, 0, int(CommsStatus.STALE), 0)
        self._failures = 0
        self._polls = self._timeouts = self._protocol_errors = self._reconnects = 0

    def _attach(self, port: Any) -> None:
        self._port = port
        if port.timeout != self.timeout_s:  # reconfiguring a pty opened 7E2 fails (docs/k3gn.md)
            port.timeout = self.timeout_s

    @property
    def stats(self) -> K3GNGatewayStats:
        """Counters since start; polls and reconnects wrap like their DBC signals."""
        return K3GNGatewayStats(
            polls=self._polls % DBC_POLLS_MODULO,
            timeouts=self._timeouts % DBC_POLLS_MODULO,
            protocol_errors=self._protocol_errors % DBC_POLLS_MODULO,
            reconnects=self._reconnects % DBC_RECONNECTS_MODULO,
        )

    def reopen(self) -> bool:
        """Close the port and open a new one with ``port_factory``; True on success.

        Returns
        -------
        bool
            True if a new port is open; False without ``port_factory`` or if it failed.
        """
        self.close()
        if self.port_factory is None:
            return False
        try:
            self._attach(self.port_factory())
        except _PORT_FAILURES:
            return False
        self._reconnects += 1
        self._decimal_point = None
        return True

    def close(self) -> None:
        """Close the port if one is open."""
        if self._port is not None:
            with contextlib.suppress(serial.SerialException, OSError):
                self._port.close()
            self._port = None

    def poll(self) -> K3GNReading:
        """One poll of the meter: the fresh reading, or the last good one marked with the cause.

        Returns
        -------
        K3GNReading
            The signals of K3GNDisplay; ``comms_status`` OK, the cause of the failure, or Stale.
        """
        self._polls += 1
        try:
            if self._port is None and not self.reopen():
                raise _PollError(CommsStatus.PORT_LOST)
            reading = self._read_meter()
        except _PORT_FAILURES:
            self.close()
            return self._failed(CommsStatus.PORT_LOST)
        except _PollError as failure:
            if failure.status is CommsStatus.TIMEOUT:
                self._timeouts += 1
            elif failure.status is not CommsStatus.PORT_LOST:
                self._protocol_errors += 1
            return self._failed(failure.status)
        self._failures = 0
        self._last = reading
        return reading

    def _failed(self, status: CommsStatus) -> K3GNReading:
        self._failures += 1
        if self._failures >= self.stale_after_polls:
            status = CommsStatus.STALE
        return dataclasses.replace(self._last, comms_status=int(status))

    def _read_meter(self) -> K3GNReading:
        if self._decimal_point is None:
            self._decimal_point = self._read(self._dp_var, 1)[0]
        status_var, pv_var = self._status_var, self._pv_var
        first = min(status_var.address, pv_var.address)
        count = abs(pv_var.address - status_var.address) + 1
        values = self._read(status_var if first == status_var.address else pv_var, count)
        status = values[status_var.address - first]
        bits = self.config.status_bits

        def bit(position: int) -> int:
            return (status >> position) & 1

        return K3GNReading(
            present_value=values[pv_var.address - first],
            decimal_point=self._decimal_point,
            comp_h=bit(bits.output_h),
            comp_pass=bit(bits.output_pass),
            comp_l=bit(bits.output_l),
            comms_status=int(CommsStatus.OK),
            meter_status=bit(bits.no_measurement)
            | bit(bits.outside_display_range) << 1
            | bit(bits.input_error) << 2,
        )

    def _read(self, first: Variable, count: int) -> list[int]:
        """``count`` signed elements from ``first`` onwards."""
        self._port.reset_input_buffer()
        if self.protocol == "compoway":
            self._port.write(compowayf.encode_read(self.unit, first.var_type, first.address, count))
            return self._compoway_values(self._compoway_frame(), first.var_type, count)
        self._port.write(modbus.encode_read_holding(self.unit, first.modbus_register, 2 * count))
        return self._modbus_values(count)

    def _byte(self) -> int:
        data = self._port.read(1)
        if not data:
            raise _PollError(CommsStatus.TIMEOUT)
        return data[0]

    def _compoway_frame(self) -> bytes:
        """Bytes up to ETX and exactly one BCC byte after it (the BCC may be 02h or 03h)."""
        limit = self.config.identity.buffer_size
        frame, noise = bytearray(), False
        for _ in range(2 * limit):
            data = self._port.read(1)
            if not data:
                raise _PollError(CommsStatus.GARBAGE if noise and not frame else CommsStatus.TIMEOUT)
            if data[0] == compowayf.STX:
                frame = bytearray(data)
            elif not frame:
                noise = True
            else:
                frame += data
                if data[0] == compowayf.ETX:
                    return bytes(frame) + bytes([self._byte()])
        raise _PollError(CommsStatus.GARBAGE)

    def _compoway_values(self, frame: bytes, var_type: int, count: int) -> list[int]:
        try:
            response = compowayf.decode_response(frame)
        except compowayf.FrameError as exc:
            raise _PollError(
                CommsStatus.CHECKSUM_ERROR if exc.kind == "bcc" else CommsStatus.GARBAGE
            ) from None
        if response.node != f"{self.unit:02d}" or response.sub_address != "00":
            raise _PollError(CommsStatus.GARBAGE)
        if response.end_code == compowayf.EndCode.COMMAND:
            raise _PollError(CommsStatus.RESPONSE_CODE_ERROR)
        if response.end_code != compowayf.EndCode.NORMAL:
            raise _PollError(CommsStatus.END_CODE_ERROR)
        width = element_width(var_type)
        data = response.data
        if response.mrc_src != compowayf.READ_VARIABLE or response.response_code != "0000":
            raise _PollError(CommsStatus.GARBAGE)
        if len(data) != width * count or not set(data) <= compowayf.HEX_DIGITS:
            raise _PollError(CommsStatus.GARBAGE)
        return [to_signed(int(data[i : i + width], 16), width) for i in range(0, len(data), width)]

    def _modbus_values(self, count: int) -> list[int]:
        header = bytes([self._byte(), self._byte()])
        if header[0] != self.unit or header[1] not in (modbus.READ_HOLDING, modbus.READ_HOLDING | 0x80):
            raise _PollError(CommsStatus.GARBAGE)
        if header[1] & 0x80:
            frame = header + bytes(self._byte() for _ in range(3))
            ok = modbus.crc_ok(frame)
            raise _PollError(CommsStatus.RESPONSE_CODE_ERROR if ok else CommsStatus.CHECKSUM_ERROR)
        length = self._byte()
        frame = header + bytes([length]) + bytes(self._byte() for _ in range(length + 2))
        if not modbus.crc_ok(frame):
            raise _PollError(CommsStatus.CHECKSUM_ERROR)
        if length != 4 * count:
            raise _PollError(CommsStatus.GARBAGE)
        payload = frame[3:-2]
        return [to_signed(int.from_bytes(payload[i : i + 4], "big"), 8) for i in range(0, length, 4)]
