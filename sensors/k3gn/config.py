"""The K3GN's configuration, read from ``sensors/k3gn/k3gn.toml`` and an optional override file.

Everything the K3GN manual would have to confirm (instruments.md 1.1-1.11, flags [S]/[M]) lives in
the file, not in code. A user file is merged over the shipped defaults table by table, so it only
needs the keys it changes; an unknown key or an impossible value raises
:class:`model.errors.ParameterError` naming the key and the value.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from model.errors import ParameterError
from model.tomlfile import read_packaged_toml, read_user_toml
from sensors.k3gn.variables import MEASUREMENT_NAMES, SETTING_NAMES, Variable, VariableMap, element_width

PROTOCOLS = ("compoway", "modbus")
SIGNALS = ("current", "voltage")
OPERATION_NAMES = (
    "communications_writing",
    "reset",
    "bank_select",
    "software_reset",
    "move_to_setting_area_1",
    "initialise_settings",
)


@dataclass(frozen=True)
class IdentityConfig:
    """05 03 machine attributes and the C0/0000 version word."""

    model: str
    buffer_size: int
    version: int


@dataclass(frozen=True)
class InputConfig:
    """DC input: ``signal`` 'current' [A] or 'voltage' [V], range and input-error margin (fraction)."""

    signal: str
    range_low: float
    range_high: float
    error_margin: float


@dataclass(frozen=True)
class ScalingConfig:
    """Two-point scaling input_1 -> display_1, input_2 -> display_2 [input unit -> km/h]."""

    input_1: float
    display_1: float
    input_2: float
    display_2: float
    decimal_point: int


@dataclass(frozen=True)
class DisplayConfig:
    """Display limits as integers without the decimal point."""

    minimum: int
    maximum: int


@dataclass(frozen=True)
class SamplingConfig:
    """Sampling period [ns] and number of samples averaged per display refresh."""

    period_ns: int
    averaging_samples: int

    @property
    def refresh_ns(self) -> int:
        """Display refresh period = sampling period x averaging samples [ns]."""
        return self.period_ns * self.averaging_samples


@dataclass(frozen=True)
class ComparatorConfig:
    """Default speed band [km/h]: H above ``high``, L below ``low``, with ``hysteresis``."""

    high: float
    low: float
    hysteresis: float


@dataclass(frozen=True)
class StatusBits:
    """Bit positions in the status variable (C0/0001)."""

    no_measurement: int
    outside_display_range: int
    input_error: int
    output_h: int
    output_pass: int
    output_l: int


@dataclass(frozen=True)
class SerialSettings:
    """Character framing of one protocol: data bits, parity ('N', 'E', 'O'), stop bits."""

    data_bits: int
    parity: str
    stop_bits: int

    @property
    def bits_per_character(self) -> int:
        """Start bit + data + parity + stop bits."""
        return 1 + self.data_bits + (0 if self.parity == "N" else 1) + self.stop_bits


@dataclass(frozen=True)
class CommsConfig:
    """RS-485 settings and protocol limits."""

    protocol: str
    unit: int
    baud: int
    send_wait_s: float
    max_read_elements: int
    max_write_elements: int
    compoway: SerialSettings
    modbus: SerialSettings

    def framing(self, protocol: str) -> SerialSettings:
        """The character framing of ``protocol``."""
        return self.compoway if protocol == "compoway" else self.modbus


@dataclass(frozen=True)
class ConditionerConfig:
    """F/V conditioner: output at 0 Hz and at full scale [A or V], lag [s], saturation (fraction)."""

    output: str
    output_low: float
    output_high: float
    full_scale_hz: float
    time_constant_s: float
    saturation: float


@dataclass(frozen=True)
class DemoConfig:
    """Demo speed signal of ``lgp30 k3gn``: mean + amplitude x sin(2 pi t / period) [km/h]."""

    pulses_per_m: float
    mean_speed_kmh: float
    amplitude_kmh: float
    period_s: float


@dataclass(frozen=True)
class K3GNConfig:
    """The whole K3GN configuration."""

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


class _Table:
    """One TOML table: typed access that names ``section.key`` in every error."""

    def __init__(self, raw: dict[str, Any], section: str) -> None:
        if not isinstance(raw, dict):
            raise ParameterError(f"k3gn config: [{section}] = {raw!r} is not a table")
        self.raw, self.section = raw, section

    def fail(self, key: str, reason: str) -> ParameterError:
        return ParameterError(f"k3gn config: {self.section}.{key} = {self.raw.get(key)!r} ({reason})")

    def number(self, key: str, low: float | None = None, high: float | None = None) -> float:
        value = self.raw.get(key)
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.fail(key, "expected a number")
        if (low is not None and value < low) or (high is not None and value > high):
            raise self.fail(key, f"expected {low} <= value <= {high}")
        return float(value)

    def integer(self, key: str, low: int, high: int) -> int:
        value = self.raw.get(key)
        if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
            raise self.fail(key, f"expected an integer {low}..{high}")
        return value

    def choice(self, key: str, choices: tuple[str, ...]) -> str:
        value = self.raw.get(key)
        if value not in choices:
            raise self.fail(key, f"expected one of {', '.join(choices)}")
        return value

    def text(self, key: str) -> str:
        value = self.raw.get(key)
        if not isinstance(value, str):
            raise self.fail(key, "expected a string")
        return value


def _merge(base: dict[str, Any], override: dict[str, Any], section: str = "") -> dict[str, Any]:
    merged = dict(base)
    for key, value in override.items():
        name = f"{section}.{key}" if section else key
        if key not in base:
            raise ParameterError(f"k3gn config: unknown key {name} = {value!r}")
        if isinstance(base[key], dict) and isinstance(value, dict):
            merged[key] = _merge(base[key], value, name)
        else:
            merged[key] = value
    return merged


def _serial(raw: dict[str, Any], section: str) -> SerialSettings:
    t = _Table(raw, section)
    return SerialSettings(
        data_bits=t.integer("data_bits", 7, 8),
        parity=t.choice("parity", ("N", "E", "O")),
        stop_bits=t.integer("stop_bits", 1, 2),
    )


def _variable(raw: dict[str, Any], index: int) -> Variable:
    t = _Table(raw, f"variable_map.variables[{index}]")
    name = t.choice("name", MEASUREMENT_NAMES + SETTING_NAMES)
    var_type = t.integer("type", 0x00, 0xFF)
    if element_width(var_type) is None:
        raise t.fail("type", "expected a Cx or 8x variable type")
    access = t.choice("access", ("r", "rw") if name in SETTING_NAMES else ("r",))
    return Variable(
        name=name,
        var_type=var_type,
        address=t.integer("address", 0, 0xFFFF),
        writable=access == "rw",
        area=t.integer("area", 0, 1),
    )


def _variable_map(raw: dict[str, Any]) -> VariableMap:
    t = _Table(raw, "variable_map")
    items = raw.get("variables")
    if not isinstance(items, list) or not items:
        raise t.fail("variables", "expected a non-empty list of tables")
    variables = tuple(_variable(item, i) for i, item in enumerate(items))
    names = [v.name for v in variables]
    places = [(v.var_type, v.address) for v in variables]
    if len(set(names)) != len(names) or len(set(places)) != len(places):
        raise t.fail("variables", "names and (type, address) pairs must be unique")
    for required in ("status", "present_value", "decimal_point"):
        if required not in names:
            raise t.fail("variables", f"the map needs a variable {required!r}")
    confirmed = raw.get("confirmed")
    if not isinstance(confirmed, bool):
        raise t.fail("confirmed", "expected true or false")
    return VariableMap(name=t.text("name"), confirmed=confirmed, variables=variables)


def _build(raw: dict[str, Any]) -> K3GNConfig:
    ident, inp = _Table(raw["identity"], "identity"), _Table(raw["input"], "input")
    scal = _Table(raw["scaling"], "scaling")
    disp, samp = _Table(raw["display"], "display"), _Table(raw["sampling"], "sampling")
    comp, bits = _Table(raw["comparator"], "comparator"), _Table(raw["status_bits"], "status_bits")
    comms, cond = _Table(raw["comms"], "comms"), _Table(raw["conditioner"], "conditioner")
    demo = _Table(raw["demo"], "demo")

    model = ident.text("model")
    if len(model) > 10 or not model.isascii():
        raise ident.fail("model", "expected at most 10 ASCII characters")
    signal = inp.choice("signal", SIGNALS)
    input_cfg = InputConfig(
        signal=signal,
        range_low=inp.number("range_low"),
        range_high=inp.number("range_high"),
        error_margin=inp.number("error_margin", 0.0, 1.0),
    )
    if input_cfg.range_high <= input_cfg.range_low:
        raise inp.fail("range_high", f"expected more than range_low = {input_cfg.range_low}")
    scaling = ScalingConfig(
        input_1=scal.number("input_1"),
        display_1=scal.number("display_1"),
        input_2=scal.number("input_2"),
        display_2=scal.number("display_2"),
        decimal_point=scal.integer("decimal_point", 0, 4),
    )
    if scaling.input_2 == scaling.input_1:
        raise scal.fail("input_2", "must differ from input_1")
    display = DisplayConfig(
        minimum=disp.integer("minimum", -19999, 0), maximum=disp.integer("maximum", 1, 99999)
    )
    sampling = SamplingConfig(
        period_ns=round(samp.number("period_s", 1e-4, 10.0) * 1e9),
        averaging_samples=samp.integer("averaging_samples", 1, 1024),
    )
    comparator = ComparatorConfig(
        high=comp.number("high"), low=comp.number("low"), hysteresis=comp.number("hysteresis", 0.0)
    )
    if comparator.low > comparator.high:
        raise comp.fail("low", f"expected at most high = {comparator.high}")
    status_bits = StatusBits(**{key: bits.integer(key, 0, 31) for key in StatusBits.__dataclass_fields__})
    if len(set(vars(status_bits).values())) != len(vars(status_bits)):
        raise ParameterError(f"k3gn config: status_bits = {raw['status_bits']!r} (positions must differ)")
    protocol = comms.choice("protocol", PROTOCOLS)
    comms_cfg = CommsConfig(
        protocol=protocol,
        unit=comms.integer("unit", 0, 99),
        baud=comms.integer("baud", 300, 115200),
        send_wait_s=comms.number("send_wait_s", 0.0, 0.099),
        max_read_elements=comms.integer("max_read_elements", 1, 99),
        max_write_elements=comms.integer("max_write_elements", 1, 99),
        compoway=_serial(raw["comms"]["compoway"], "comms.compoway"),
        modbus=_serial(raw["comms"]["modbus"], "comms.modbus"),
    )
    if comms_cfg.modbus.data_bits != 8:
        raise _Table(raw["comms"]["modbus"], "comms.modbus").fail("data_bits", "Modbus RTU needs 8")
    exc = _Table(raw["modbus_exceptions"], "modbus_exceptions")
    modbus_exceptions = {code: exc.integer(code, 1, 4) for code in raw["modbus_exceptions"]}
    for code in modbus_exceptions:
        if len(code) != 4 or any(ch not in "0123456789ABCDEF" for ch in code):
            raise exc.fail(code, "keys are 4-character CompoWay/F response codes such as '1101'")
    ops = _Table(raw["operation_commands"], "operation_commands")
    operation_commands = {name: ops.integer(name, 0, 0xFF) for name in raw["operation_commands"]}
    for name in operation_commands:
        if name not in OPERATION_NAMES:
            raise ops.fail(name, f"unknown command; expected one of {', '.join(OPERATION_NAMES)}")
    if len(set(operation_commands.values())) != len(operation_commands):
        raise ParameterError(f"k3gn config: operation_commands = {operation_commands!r} (codes must differ)")
    conditioner = ConditionerConfig(
        output=cond.choice("output", SIGNALS),
        output_low=cond.number("output_low"),
        output_high=cond.number("output_high"),
        full_scale_hz=cond.number("full_scale_hz", 1e-3),
        time_constant_s=cond.number("time_constant_s", 0.0),
        saturation=cond.number("saturation", 1.0, 2.0),
    )
    if conditioner.output != signal:
        raise cond.fail("output", f"must match input.signal = {signal!r}")
    return K3GNConfig(
        identity=IdentityConfig(
            model=model,
            buffer_size=ident.integer("buffer_size", 32, 0xFFFF),
            version=ident.integer("version", 0, 0x7FFFFFFF),
        ),
        input=input_cfg,
        scaling=scaling,
        display=display,
        sampling=sampling,
        comparator=comparator,
        status_bits=status_bits,
        comms=comms_cfg,
        modbus_exceptions=modbus_exceptions,
        operation_commands=operation_commands,
        conditioner=conditioner,
        demo=DemoConfig(
            pulses_per_m=demo.number("pulses_per_m", 1e-3),
            mean_speed_kmh=demo.number("mean_speed_kmh"),
            amplitude_kmh=demo.number("amplitude_kmh", 0.0),
            period_s=demo.number("period_s", 1e-3),
        ),
        variable_map=_variable_map(raw["variable_map"]),
    )


def default_table() -> dict[str, Any]:
    """The shipped ``k3gn.toml`` as a raw table."""
    return read_packaged_toml("sensors.k3gn", "k3gn.toml")


def load_config(path: str | Path | None = None) -> K3GNConfig:
    """The shipped configuration, with the file at ``path`` (if any) merged over it.

    Raises
    ------
    ParameterError
        An unknown key, a malformed file or an impossible value (the message names it).
    """
    raw = default_table()
    if path is not None:
        raw = _merge(raw, read_user_toml(path, "k3gn config"))
    return _build(raw)


def config_from_table(raw: dict[str, Any]) -> K3GNConfig:
    """A configuration from an already parsed table merged over the shipped defaults."""
    return _build(_merge(default_table(), raw))
