"""The logger's calibration: frames to engineering units, as configuration (``daq/calibration.toml``).

The calibration is recorded with the data (MCAP metadata ``calibration``) so that an offline analysis
reproduces the live numbers, and a field engineer can replace every value by the result of a
calibration run (shunt calibration, hard-surface rolling radius, radar calibration distance).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields, replace
from pathlib import Path
from typing import Any

from pydantic import Field, model_validator

from model.errors import ParameterError
from model.schema import Bound, FileModel, quantity, validate
from model.tomlfile import read_packaged_toml, read_user_toml

#: the bounds of a calibration's numbers, with the reason each holds
SENSITIVITY = Bound("mV/V per N*m", ge=1e-6, le=1.0, reason="a 2 mV/V bridge at 2 N*m .. 2 MN*m full scale")
ZERO_OFFSET = Bound("mV/V", ge=-10.0, le=10.0, reason="a bridge beyond 10 mV/V offset is broken")
ADC_BITS = Bound("bit", ge=8, le=32, reason="the DBC's BridgeCounts is int24; ADCs have 8..32 bits")
AMPLIFIER_GAIN = Bound("", ge=1.0, le=65535.0, reason="the DBC's AmplifierGain signal range")
ADC_FULL_SCALE = Bound("V", ge=0.1, le=25.5, reason="the DBC's AdcFullScale signal range")
DRIVEN_WHEELS = Bound("", ge=1, le=16, reason="wheels of one vehicle")
ROLLING_RADIUS = Bound("m", ge=0.1, le=2.0, reason="a vehicle tyre; the LGP-30's is 0.6 m")
FILE_ROLLING_RADIUS = Bound("m", ge=0.0, le=2.0, reason="0 = from the scenario's tyre, else a tyre's radius")
RADAR_PULSES = Bound("1/m", ge=1.0, le=10_000.0, reason="ISO 11786 radars give 130 /m")
PICKUP_TEETH = Bound("", ge=1, le=10_000, reason="teeth of one gear")
GEAR_RATIO = Bound("", ge=0.01, le=100.0, reason="pickup shaft to wheel")
DISPLAY_TO_MPS = Bound("m/s per count", ge=1e-6, le=10.0, reason="km/h with 0..4 decimals is 2.8e-5..0.28")
PERIOD = Bound("s", ge=1e-3, le=10.0, reason="the fastest frames come every 1 ms")
GATE = Bound("s", ge=1e-3, le=60.0, reason="an averaging gate within one stretch of the run")
MIN_SPEED = Bound("m/s", ge=0.0, le=10.0, reason="below the target speeds")


class _Torque(FileModel):
    bridge_sensitivity_mv_v_per_nm: float = quantity(SENSITIVITY, "bridge output per hub torque")
    zero_offset_mv_v: float = quantity(ZERO_OFFSET, "bridge zero offset")
    adc_bits: int = quantity(ADC_BITS, "ADC resolution")
    default_amplifier_gain: float = quantity(AMPLIFIER_GAIN, "gain until a TorqueAmpConfig frame")
    default_adc_full_scale_v: float = quantity(ADC_FULL_SCALE, "ADC full scale until a TorqueAmpConfig frame")


class _Wheel(FileModel):
    driven_wheels: int = quantity(DRIVEN_WHEELS, "driven wheels")
    rolling_radius_m: float = quantity(FILE_ROLLING_RADIUS, "hard-surface rolling radius")


class _Radar(FileModel):
    pulses_per_m: float = quantity(RADAR_PULSES, "radar pulses per metre")


class _Pickup(FileModel):
    teeth: int = quantity(PICKUP_TEETH, "pickup teeth")
    gear_ratio: float = quantity(GEAR_RATIO, "pickup gear ratio")


class _K3GN(FileModel):
    display_to_mps: float = quantity(DISPLAY_TO_MPS, "K3GN display units to m/s")


class _Windows(FileModel):
    period_s: float = quantity(PERIOD, "output period of the derived channels")
    gate_s: float = quantity(GATE, "averaging gate")
    min_speed_mps: float = quantity(MIN_SPEED, "slip undefined below this theoretical speed")

    @model_validator(mode="after")
    def _whole_periods(self) -> _Windows:
        ratio = self.gate_s / self.period_s
        if abs(ratio - round(ratio)) > 1e-9:
            raise ValueError(
                f"gate_s = {self.gate_s!r}: must be a whole multiple of period_s = {self.period_s}"
            )
        return self


class _Provenance(FileModel):
    source: str = Field("", max_length=2000)
    method: str = Field("", max_length=2000)


class CalibrationFile(FileModel):
    """A calibration TOML: one table per instrument, SI units unless the key says otherwise."""

    torque: _Torque
    wheel: _Wheel
    radar: _Radar
    pickup: _Pickup
    k3gn: _K3GN
    windows: _Windows
    provenance: _Provenance = _Provenance()


@dataclass(frozen=True)
class Calibration:
    """Conversion constants of the logger (SI units unless the name says otherwise).

    Parameters
    ----------
    bridge_sensitivity_mv_v_per_nm : float
        Torque bridge output per hub torque [mV/V per N*m].
    zero_offset_mv_v : float
        Torque bridge zero offset [mV/V].
    adc_bits : int
        ADC resolution [bit].
    default_amplifier_gain : float
        Amplifier gain until a TorqueAmpConfig frame [-].
    default_adc_full_scale_v : float
        ADC full scale until a TorqueAmpConfig frame [V].
    driven_wheels : int
        Driven wheels [-].
    rolling_radius_m : float
        Hard-surface rolling radius [m].
    radar_pulses_per_m : float
        Radar pulses per metre [1/m].
    pickup_teeth : int
        Wheel-speed pickup teeth [-].
    pickup_gear_ratio : float
        Pickup shaft to wheel gear ratio [-].
    k3gn_display_to_mps : float
        K3GN display units to speed [m/s per count].
    period_s : float
        Output period of the derived channels [s].
    gate_s : float
        Averaging gate [s], a whole multiple of ``period_s``.
    min_speed_mps : float
        Slip is undefined below this theoretical speed [m/s].
    source : str, optional
        Where the values come from (provenance).
    method : str, optional
        How they were obtained (provenance).
    """

    bridge_sensitivity_mv_v_per_nm: float
    zero_offset_mv_v: float
    adc_bits: int
    default_amplifier_gain: float
    default_adc_full_scale_v: float
    driven_wheels: int
    rolling_radius_m: float
    radar_pulses_per_m: float
    pickup_teeth: int
    pickup_gear_ratio: float
    k3gn_display_to_mps: float
    period_s: float
    gate_s: float
    min_speed_mps: float
    source: str = ""
    method: str = ""

    def __post_init__(self) -> None:
        validate(CalibrationFile, self.as_table(), "calibration")
        ROLLING_RADIUS.check(self.rolling_radius_m, "calibration: wheel.rolling_radius_m")

    def as_table(self) -> dict[str, dict[str, Any]]:
        """The calibration with the tables and keys of a calibration file.

        Returns
        -------
        dict of str to dict
            Table name to (key to value), as in ``daq/calibration.toml``.
        """
        table: dict[str, dict[str, Any]] = {}
        for (section, key), name in _KEYS.items():
            table.setdefault(section, {})[key] = getattr(self, name)
        return table

    @property
    def period_ns(self) -> int:
        """The output period [ns]."""
        return round(self.period_s * 1e9)

    @property
    def gate_windows(self) -> int:
        """The gate as a number of output periods."""
        return round(self.gate_s / self.period_s)

    def as_metadata(self) -> dict[str, str]:
        """The calibration as MCAP metadata (string to string).

        Returns
        -------
        dict of str to str
            Field name to its value (numbers as their ``repr``).
        """
        return {k: repr(v) if not isinstance(v, str) else v for k, v in asdict(self).items()}

    @classmethod
    def from_metadata(cls, meta: dict[str, str]) -> Calibration:
        """Inverse of :meth:`as_metadata`; unknown keys are an error.

        Parameters
        ----------
        meta : dict of str to str
            The MCAP metadata ``calibration``.

        Returns
        -------
        Calibration
            The calibration it records.

        Raises
        ------
        model.errors.ParameterError
            For an unknown key or a value that is not a number.
        """
        kinds = {f.name: f.type for f in fields(cls)}
        unknown = sorted(set(meta) - set(kinds))
        if unknown:
            raise ParameterError(f"calibration metadata: unknown keys {unknown}")
        values: dict[str, object] = {}
        for name, text in meta.items():
            kind = kinds[name]
            try:
                values[name] = text if kind == "str" else (int(text) if kind == "int" else float(text))
            except ValueError:
                raise ParameterError(f"calibration metadata: {name}={text!r} is not a number") from None
        return cls(**values)  # type: ignore[arg-type]

    def with_rolling_radius(self, radius_m: float) -> Calibration:
        """A copy with the rolling radius set (used when the file leaves it to the scenario).

        Parameters
        ----------
        radius_m : float
            Rolling radius [m].

        Returns
        -------
        Calibration
            The copy.
        """
        return replace(self, rolling_radius_m=radius_m)


_KEYS = {
    ("torque", "bridge_sensitivity_mv_v_per_nm"): "bridge_sensitivity_mv_v_per_nm",
    ("torque", "zero_offset_mv_v"): "zero_offset_mv_v",
    ("torque", "adc_bits"): "adc_bits",
    ("torque", "default_amplifier_gain"): "default_amplifier_gain",
    ("torque", "default_adc_full_scale_v"): "default_adc_full_scale_v",
    ("wheel", "driven_wheels"): "driven_wheels",
    ("wheel", "rolling_radius_m"): "rolling_radius_m",
    ("radar", "pulses_per_m"): "radar_pulses_per_m",
    ("pickup", "teeth"): "pickup_teeth",
    ("pickup", "gear_ratio"): "pickup_gear_ratio",
    ("k3gn", "display_to_mps"): "k3gn_display_to_mps",
    ("windows", "period_s"): "period_s",
    ("windows", "gate_s"): "gate_s",
    ("windows", "min_speed_mps"): "min_speed_mps",
    ("provenance", "source"): "source",
    ("provenance", "method"): "method",
}


def load_calibration(path: str | Path | None = None, *, rolling_radius_m: float | None = None) -> Calibration:
    """Read a calibration TOML (default: the packaged ``daq/calibration.toml``).

    A rolling radius of 0 in the file means "from the scenario": pass ``rolling_radius_m``.

    Parameters
    ----------
    path : str or pathlib.Path, optional
        The calibration file; None for the packaged one.
    rolling_radius_m : float, optional
        Rolling radius [m] used where the file gives 0.

    Returns
    -------
    Calibration
        The calibration.

    Raises
    ------
    model.errors.ParameterError
        Naming the file, the key and the value for anything the :class:`CalibrationFile` schema refuses.
    """
    if path is None:
        table, where = read_packaged_toml("daq", "calibration.toml"), "calibration 'daq/calibration.toml'"
    else:
        table, where = read_user_toml(path, "calibration file"), f"calibration file {str(path)!r}"
    checked = validate(CalibrationFile, table, where).model_dump()
    values = {name: checked[section][key] for (section, key), name in _KEYS.items()}
    if rolling_radius_m is not None and not values["rolling_radius_m"]:
        values["rolling_radius_m"] = rolling_radius_m
    ROLLING_RADIUS.check(values["rolling_radius_m"], f"{where}: wheel.rolling_radius_m")
    return Calibration(**values)
