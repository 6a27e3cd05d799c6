"""The K3GN's configuration, read from ``sensors/k3gn/k3gn.toml`` and an optional override file.

Everything the K3GN manual would have to confirm (instruments.md 1.1-1.11, flags [S]/[M]) lives in
the file, not in code. A user file is merged over the shipped defaults table by table, so it only
needs the keys it changes. The merged table is checked by :class:`K3GNFile` (the validation layer
of ``model/schema.py``: types, units, bounds); an unknown key or an impossible value raises
:class:`model.errors.ParameterError` naming the file, the key and the value.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, ClassVar, Literal

from pydantic import Field, StringConstraints, model_validator

from model.schema import Bound, FileModel, quantity, validate
from model.tomlfile import read_packaged_toml, read_user_toml
from sensors.k3gn.variables import MEASUREMENT_NAMES, SETTING_NAMES, Variable, VariableMap, element_width

PROTOCOLS = ("compoway", "modbus")
SIGNALS = ("current", "voltage")


@dataclass(frozen=True)
class IdentityConfig:
    """05 03 machine attributes and the C0/0000 version word.

    Parameters
    ----------
    model : str
        05 03 model string, 10 ASCII characters at most.
    buffer_size : int
        05 03 buffer size [byte].
    version : int
        C0/0000 version word.
    """

    model: str
    buffer_size: int
    version: int


@dataclass(frozen=True)
class InputConfig:
    """DC input: ``signal`` 'current' [A] or 'voltage' [V], range and input-error margin (fraction).

    Parameters
    ----------
    signal : str
        'current' (values in A) or 'voltage' (values in V).
    range_low : float
        Lower end of the input range [A or V].
    range_high : float
        Upper end of the input range [A or V].
    error_margin : float
        Input error beyond this fraction of the span outside the range.
    """

    signal: str
    range_low: float
    range_high: float
    error_margin: float


@dataclass(frozen=True)
class ScalingConfig:
    """Two-point scaling input_1 -> display_1, input_2 -> display_2 [input unit -> km/h].

    Parameters
    ----------
    input_1 : float
        Input of scaling point 1 [A or V].
    display_1 : float
        Display of scaling point 1 [km/h].
    input_2 : float
        Input of scaling point 2 [A or V], not input_1.
    display_2 : float
        Display of scaling point 2 [km/h].
    decimal_point : int
        Digits after the decimal point, 0..4.
    """

    input_1: float
    display_1: float
    input_2: float
    display_2: float
    decimal_point: int


@dataclass(frozen=True)
class DisplayConfig:
    """Display limits as integers without the decimal point.

    Parameters
    ----------
    minimum : int
        Lowest display value, -19999..0.
    maximum : int
        Highest display value, 1..99999.
    """

    minimum: int
    maximum: int


@dataclass(frozen=True)
class SamplingConfig:
    """Sampling period [ns] and number of samples averaged per display refresh.

    Parameters
    ----------
    period_ns : int
        Sampling period [ns].
    averaging_samples : int
        Samples averaged per display refresh.
    """

    period_ns: int
    averaging_samples: int

    @property
    def refresh_ns(self) -> int:
        """Display refresh period = sampling period x averaging samples [ns]."""
        return self.period_ns * self.averaging_samples


@dataclass(frozen=True)
class ComparatorConfig:
    """Default speed band [km/h]: H above ``high``, L below ``low``, with ``hysteresis``.

    Parameters
    ----------
    high : float
        Output H above this speed [km/h].
    low : float
        Output L below this speed [km/h], not above ``high``.
    hysteresis : float
        Hysteresis of both outputs [km/h].
    """

    high: float
    low: float
    hysteresis: float


@dataclass(frozen=True)
class StatusBits:
    """Bit positions in the status variable (C0/0001).

    Parameters
    ----------
    no_measurement : int
        Bit of "no measurement".
    outside_display_range : int
        Bit of "outside display range".
    input_error : int
        Bit of "input error".
    output_h : int
        Bit of comparator output H.
    output_pass : int
        Bit of comparator output PASS.
    output_l : int
        Bit of comparator output L.
    """

    no_measurement: int
    outside_display_range: int
    input_error: int
    output_h: int
    output_pass: int
    output_l: int


@dataclass(frozen=True)
class SerialSettings:
    """Character framing of one protocol: data bits, parity ('N', 'E', 'O'), stop bits.

    Parameters
    ----------
    data_bits : int
        Data bits per character (Modbus RTU needs 8).
    parity : str
        'N' (none), 'E' (even) or 'O' (odd).
    stop_bits : int
        Stop bits, 1 or 2.
    """

    data_bits: int
    parity: str
    stop_bits: int

    @property
    def bits_per_character(self) -> int:
        """Start bit + data + parity + stop bits."""
        return 1 + self.data_bits + (0 if self.parity == "N" else 1) + self.stop_bits


@dataclass(frozen=True)
class CommsConfig:
    """RS-485 settings and protocol limits.

    Parameters
    ----------
    protocol : str
        'compoway' or 'modbus'.
    unit : int
        Unit number, 0..99 (CompoWay/F) or 1..99 (Modbus).
    baud : int
        Bit rate [bit/s].
    send_wait_s : float
        Delay before every response [s].
    max_read_elements : int
        Most elements of one read (more: response code 110B).
    max_write_elements : int
        Most elements of one write (more: response code 1001).
    compoway : SerialSettings
        Character framing of CompoWay/F.
    modbus : SerialSettings
        Character framing of Modbus RTU.
    """

    protocol: str
    unit: int
    baud: int
    send_wait_s: float
    max_read_elements: int
    max_write_elements: int
    compoway: SerialSettings
    modbus: SerialSettings

    def framing(self, protocol: str) -> SerialSettings:
        """The character framing of ``protocol``.

        Parameters
        ----------
        protocol : str
            'compoway'; anything else gives the Modbus framing.

        Returns
        -------
        SerialSettings
            Data bits, parity and stop bits of that protocol.
        """
        return self.compoway if protocol == "compoway" else self.modbus


@dataclass(frozen=True)
class ConditionerConfig:
    """F/V conditioner: output at 0 Hz and at full scale [A or V], lag [s], saturation (fraction).

    Parameters
    ----------
    output : str
        'current' or 'voltage'; must match the meter's input signal.
    output_low : float
        Output at 0 Hz [A or V].
    output_high : float
        Output at ``full_scale_hz`` [A or V].
    full_scale_hz : float
        Input frequency at full scale [Hz].
    time_constant_s : float
        First-order lag [s] (0: none).
    saturation : float
        Output limited to output_low + saturation x span (a fraction of the span, >= 1).
    """

    output: str
    output_low: float
    output_high: float
    full_scale_hz: float
    time_constant_s: float
    saturation: float


@dataclass(frozen=True)
class DemoConfig:
    """Demo speed signal of ``lgp30 k3gn``: mean + amplitude x sin(2 pi t / period) [km/h].

    Parameters
    ----------
    pulses_per_m : float
        Pulses per metre: the frequency fed to the conditioner is speed x pulses_per_m [1/m].
    mean_speed_kmh : float
        Mean speed [km/h].
    amplitude_kmh : float
        Amplitude of the sine [km/h].
    period_s : float
        Period of the sine [s].
    """

    pulses_per_m: float
    mean_speed_kmh: float
    amplitude_kmh: float
    period_s: float


@dataclass(frozen=True)
class K3GNConfig:
    """The whole K3GN configuration.

    Parameters
    ----------
    identity : IdentityConfig
        Machine attributes and version (``[identity]``).
    input : InputConfig
        The DC analog input (``[input]``).
    scaling : ScalingConfig
        Two-point scaling (``[scaling]``).
    display : DisplayConfig
        Display limits (``[display]``).
    sampling : SamplingConfig
        Sampling period and averaging (``[sampling]``).
    comparator : ComparatorConfig
        The default speed band (``[comparator]``).
    status_bits : StatusBits
        Bit positions in the status word (``[status_bits]``).
    comms : CommsConfig
        RS-485 settings and protocol limits (``[comms]``).
    modbus_exceptions : dict of str to int
        CompoWay/F response code such as '1101' -> Modbus exception code.
    operation_commands : dict of str to int
        Operation command name -> its code (30 05, Modbus register 0000h).
    conditioner : ConditionerConfig
        The F/V conditioner ahead of the meter (``[conditioner]``).
    demo : DemoConfig
        The demo speed signal of ``lgp30 k3gn`` (``[demo]``).
    variable_map : VariableMap
        The variable map (``[variable_map]``).
    """

    identity: IdentityConfig
    input: InputConfig
    scaling: ScalingConfig
    display: DisplayConfig
    sampling: SamplingConfig
    comparator: ComparatorConfig
    status_bits: StatusBits
    comms: CommsConfig
    modbus_exceptions: dict[str, int]
    operation_commands: dict[str, int]
    conditioner: ConditionerConfig
    demo: DemoConfig
    variable_map: VariableMap


# The file's schema (model/schema.py): every number typed, finite and bounded with its unit.
ANALOG = Bound("A or V", ge=-20.0, le=20.0, reason="K3GN DC inputs span 0-20 mA or +-10 V")
DISPLAY = Bound("km/h", ge=-19999.0, le=99999.0, reason="the 5-digit display")
DISPLAY_SPAN = Bound("km/h", ge=0.0, le=99999.0, reason="the 5-digit display")
SAMPLING_PERIOD = Bound("s", ge=1e-4, le=10.0, reason="K3-series sampling periods")
SEND_WAIT = Bound("s", ge=0.0, le=0.099, reason="the CompoWay/F send wait 0..99 ms")
FULL_SCALE = Bound("Hz", ge=1e-3, le=1e6, reason="an F/V converter's input range")
LAG = Bound("s", ge=0.0, le=100.0, reason="a first-order lag of an F/V converter")
SATURATION = Bound("", ge=1.0, le=2.0, reason="fraction of the output span")
PULSES_PER_M = Bound("1/m", ge=1e-3, le=10_000.0, reason="ISO 11786 radars give 130 /m")
DEMO_SPEED = Bound("km/h", ge=0.0, le=60.0, reason="a field vehicle")
UNIT = Bound("", ge=0, le=99, reason="CompoWay/F unit numbers 00..99 (Modbus 1..99)")
BAUD = Bound("bit/s", ge=300, le=115_200, reason="RS-485 rates of the K3 series")
DEMO_PERIOD = Bound("s", ge=1e-3, le=86_400.0, reason="within a day")


def _int(lo: int, hi: int, description: str = "") -> Any:
    return Field(ge=lo, le=hi, description=description or None)


class _Identity(FileModel):
    model: str = Field(max_length=10, pattern=r"^[\x20-\x7e]*$", description="10 ASCII characters at most")
    buffer_size: int = _int(32, 0xFFFF, "05 03 buffer size [byte]")
    version: int = _int(0, 0x7FFFFFFF)


class _Input(FileModel):
    signal: Literal[SIGNALS]  # type: ignore[valid-type]
    range_low: float = quantity(ANALOG, "lower end of the input range")
    range_high: float = quantity(ANALOG, "upper end of the input range")
    error_margin: float = Field(ge=0.0, le=1.0, description="fraction of the span")

    @model_validator(mode="after")
    def _ordered(self) -> _Input:
        if self.range_high <= self.range_low:
            raise ValueError(f"range_high = {self.range_high!r}: must be > range_low = {self.range_low}")
        return self


class _Scaling(FileModel):
    input_1: float = quantity(ANALOG, "input of scaling point 1")
    display_1: float = quantity(DISPLAY, "display of scaling point 1")
    input_2: float = quantity(ANALOG, "input of scaling point 2")
    display_2: float = quantity(DISPLAY, "display of scaling point 2")
    decimal_point: int = _int(0, 4, "digits after the decimal point")

    @model_validator(mode="after")
    def _two_points(self) -> _Scaling:
        if self.input_2 == self.input_1:
            raise ValueError(f"input_2 = {self.input_2!r}: must differ from input_1")
        return self


class _Display(FileModel):
    minimum: int = _int(-19999, 0)
    maximum: int = _int(1, 99999)


class _Sampling(FileModel):
    period_s: float = quantity(SAMPLING_PERIOD, "sampling period")
    averaging_samples: int = _int(1, 1024)


class _Comparator(FileModel):
    high: float = quantity(DISPLAY, "H above")
    low: float = quantity(DISPLAY, "L below")
    hysteresis: float = quantity(DISPLAY_SPAN, "hysteresis")

    @model_validator(mode="after")
    def _ordered(self) -> _Comparator:
        if self.low > self.high:
            raise ValueError(f"low = {self.low!r}: must be <= high = {self.high}")
        return self


class _Distinct(FileModel):
    """A table whose values must all differ; ``_values`` names them in the error."""

    _values: ClassVar[str]

    @model_validator(mode="after")
    def _distinct(self) -> _Distinct:
        if len(set(self.model_dump().values())) != len(type(self).model_fields):
            raise ValueError(f"{self.model_dump()}: {self._values} must differ")
        return self


class _StatusBits(_Distinct):
    _values = "bit positions"

    no_measurement: int = _int(0, 31)
    outside_display_range: int = _int(0, 31)
    input_error: int = _int(0, 31)
    output_h: int = _int(0, 31)
    output_pass: int = _int(0, 31)
    output_l: int = _int(0, 31)


class _Serial(FileModel):
    data_bits: int = _int(7, 8)
    parity: Literal["N", "E", "O"]
    stop_bits: int = _int(1, 2)


class _ModbusSerial(_Serial):
    data_bits: int = Field(ge=8, le=8, description="Modbus RTU needs 8")


class _Comms(FileModel):
    protocol: Literal[PROTOCOLS]  # type: ignore[valid-type]
    unit: int = quantity(UNIT, "unit number")
    baud: int = quantity(BAUD, "bit rate")
    send_wait_s: float = quantity(SEND_WAIT, "delay before every response")
    max_read_elements: int = _int(1, 99)
    max_write_elements: int = _int(1, 99)
    compoway: _Serial
    modbus: _ModbusSerial


class _OperationCommands(_Distinct):
    _values = "codes"

    communications_writing: int = _int(0, 0xFF)
    reset: int = _int(0, 0xFF)
    bank_select: int = _int(0, 0xFF)
    software_reset: int = _int(0, 0xFF)
    move_to_setting_area_1: int = _int(0, 0xFF)
    initialise_settings: int = _int(0, 0xFF)


class _Conditioner(FileModel):
    output: Literal[SIGNALS]  # type: ignore[valid-type]
    output_low: float = quantity(ANALOG, "output at 0 Hz")
    output_high: float = quantity(ANALOG, "output at full scale")
    full_scale_hz: float = quantity(FULL_SCALE, "input frequency at full scale")
    time_constant_s: float = quantity(LAG, "first-order lag")
    saturation: float = quantity(SATURATION, "output limit")


class _Demo(FileModel):
    pulses_per_m: float = quantity(PULSES_PER_M, "pulses per metre of the demo signal")
    mean_speed_kmh: float = quantity(DEMO_SPEED, "mean speed")
    amplitude_kmh: float = quantity(DEMO_SPEED, "amplitude")
    period_s: float = quantity(DEMO_PERIOD, "period of the sine")


class _Variable(FileModel):
    name: Literal[MEASUREMENT_NAMES + SETTING_NAMES]  # type: ignore[valid-type]
    type: int = _int(0x00, 0xFF, "CompoWay/F variable type, Cx or 8x")
    address: int = _int(0, 0xFFFF)
    access: Literal["r", "rw"]
    area: int = _int(0, 1)

    @model_validator(mode="after")
    def _consistent(self) -> _Variable:
        if element_width(self.type) is None:
            raise ValueError(f"type = {self.type!r}: must be a Cx or 8x variable type")
        if self.access == "rw" and self.name not in SETTING_NAMES:
            raise ValueError(f"access = 'rw': {self.name} is a measurement, read-only")
        return self


class _VariableMap(FileModel):
    name: str = Field(max_length=100)
    confirmed: bool
    variables: list[_Variable] = Field(min_length=1, max_length=64)

    @model_validator(mode="after")
    def _complete(self) -> _VariableMap:
        names = [v.name for v in self.variables]
        places = [(v.type, v.address) for v in self.variables]
        if len(set(names)) != len(names) or len(set(places)) != len(places):
            raise ValueError("variables: names and (type, address) pairs must be unique")
        for required in ("status", "present_value", "decimal_point"):
            if required not in names:
                raise ValueError(f"variables: the map needs a variable {required!r}")
        return self


class K3GNFile(FileModel):
    """``k3gn.toml`` (a user file is merged over it table by table)."""

    identity: _Identity
    input: _Input
    scaling: _Scaling
    display: _Display
    sampling: _Sampling
    comparator: _Comparator
    status_bits: _StatusBits
    comms: _Comms
    modbus_exceptions: dict[
        Annotated[str, StringConstraints(pattern=r"^[0-9A-F]{4}$")], Annotated[int, Field(ge=1, le=4)]
    ] = Field(max_length=256, description="CompoWay/F response code such as '1101' -> Modbus exception")
    operation_commands: _OperationCommands
    conditioner: _Conditioner
    demo: _Demo
    variable_map: _VariableMap

    @model_validator(mode="after")
    def _matched(self) -> K3GNFile:
        if self.conditioner.output != self.input.signal:
            raise ValueError(f"conditioner.output = {self.conditioner.output!r}: must match input.signal")
        return self


def _merge(base: dict[str, Any], override: dict[str, Any]) -> dict[str, Any]:
    """``override`` merged over ``base`` table by table (the schema then refuses unknown keys)."""
    merged = dict(base)
    for key, value in override.items():
        both = isinstance(base.get(key), dict) and isinstance(value, dict)
        merged[key] = _merge(base[key], value) if both else value
    return merged


def _build(raw: dict[str, Any], where: str) -> K3GNConfig:
    f = validate(K3GNFile, raw, where)
    vmap = f.variable_map
    return K3GNConfig(
        identity=IdentityConfig(**f.identity.model_dump()),
        input=InputConfig(**f.input.model_dump()),
        scaling=ScalingConfig(**f.scaling.model_dump()),
        display=DisplayConfig(**f.display.model_dump()),
        sampling=SamplingConfig(
            period_ns=round(f.sampling.period_s * 1e9), averaging_samples=f.sampling.averaging_samples
        ),
        comparator=ComparatorConfig(**f.comparator.model_dump()),
        status_bits=StatusBits(**f.status_bits.model_dump()),
        comms=CommsConfig(
            **f.comms.model_dump(exclude={"compoway", "modbus"}),
            compoway=SerialSettings(**f.comms.compoway.model_dump()),
            modbus=SerialSettings(**f.comms.modbus.model_dump()),
        ),
        modbus_exceptions=dict(f.modbus_exceptions),
        operation_commands=f.operation_commands.model_dump(),
        conditioner=ConditionerConfig(**f.conditioner.model_dump()),
        demo=DemoConfig(**f.demo.model_dump()),
        variable_map=VariableMap(
            name=vmap.name,
            confirmed=vmap.confirmed,
            variables=tuple(
                Variable(v.name, v.type, v.address, v.access == "rw", v.area) for v in vmap.variables
            ),
        ),
    )


def default_table() -> dict[str, Any]:
    """The shipped ``k3gn.toml`` as a raw table.

    Returns
    -------
    dict of str to Any
        The file's tables, unchecked.
    """
    return read_packaged_toml("sensors.k3gn", "k3gn.toml")


def load_config(path: str | Path | None = None) -> K3GNConfig:
    """The shipped configuration, with the file at ``path`` (if any) merged over it.

    Parameters
    ----------
    path : str or pathlib.Path or None
        A TOML file merged over the shipped ``k3gn.toml`` table by table; None for the shipped one.

    Returns
    -------
    K3GNConfig
        The checked configuration.

    Raises
    ------
    ParameterError
        An unknown key, a malformed file or an impossible value (the message names it).
    """
    if path is None:
        return _build(default_table(), "k3gn config")
    return _build(_merge(default_table(), read_user_toml(path, "k3gn config")), f"k3gn config {str(path)!r}")


def config_from_table(raw: dict[str, Any]) -> K3GNConfig:
    """A configuration from an already parsed table merged over the shipped defaults.

    Parameters
    ----------
    raw : dict of str to Any
        Tables in the layout of ``k3gn.toml``, merged over it table by table.

    Returns
    -------
    K3GNConfig
        The checked configuration.

    Raises
    ------
    model.errors.ParameterError
        An unknown key or an impossible value (the message names it).
    """
    return _build(_merge(default_table(), raw), "k3gn config")
