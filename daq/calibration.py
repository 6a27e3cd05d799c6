"""The logger's calibration: frames to engineering units, as configuration (``daq/calibration.toml``).

The calibration is recorded with the data (MCAP metadata ``calibration``) so that an offline analysis
reproduces the live numbers, and a field engineer can replace every value by the result of a
calibration run (shunt calibration, hard-surface rolling radius, radar calibration distance).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields, replace
from pathlib import Path

from model.errors import ParameterError
from model.tomlfile import read_packaged_toml, read_user_toml


@dataclass(frozen=True)
class Calibration:
    """Conversion constants of the logger (SI units unless the name says otherwise)."""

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
        positive = (
            "bridge_sensitivity_mv_v_per_nm",
            "default_amplifier_gain",
            "default_adc_full_scale_v",
            "driven_wheels",
            "rolling_radius_m",
            "radar_pulses_per_m",
            "pickup_teeth",
            "pickup_gear_ratio",
            "k3gn_display_to_mps",
            "period_s",
            "gate_s",
        )
        for name in positive:
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise ParameterError(f"calibration: {name} must be a positive number, got {value!r}")
        if self.min_speed_mps < 0:
            raise ParameterError(f"calibration: min_speed_mps must be >= 0, got {self.min_speed_mps!r}")
        ratio = self.gate_s / self.period_s
        if abs(ratio - round(ratio)) > 1e-9:
            raise ParameterError(
                f"calibration: gate_s ({self.gate_s}) must be a whole multiple of period_s ({self.period_s})"
            )

    @property
    def period_ns(self) -> int:
        return round(self.period_s * 1e9)

    @property
    def gate_windows(self) -> int:
        """The gate as a number of output periods."""
        return round(self.gate_s / self.period_s)

    def as_metadata(self) -> dict[str, str]:
        """The calibration as MCAP metadata (string to string)."""
        return {k: repr(v) if not isinstance(v, str) else v for k, v in asdict(self).items()}

    @classmethod
    def from_metadata(cls, meta: dict[str, str]) -> Calibration:
        """Inverse of :meth:`as_metadata`; unknown keys are an error."""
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
        """A copy with the rolling radius set (used when the file leaves it to the scenario)."""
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
    """
    if path is None:
        table, origin = read_packaged_toml("daq", "calibration.toml"), "daq/calibration.toml"
    else:
        table, origin = read_user_toml(path, "calibration file"), str(path)
    values: dict[str, object] = {}
    for section, entries in table.items():
        if not isinstance(entries, dict):
            raise ParameterError(f"calibration {origin}: [{section}] must be a table")
        for key, value in entries.items():
            name = _KEYS.get((section, key))
            if name is None:
                raise ParameterError(f"calibration {origin}: unknown key {section}.{key}")
            values[name] = value
    missing = sorted(set(_KEYS.values()) - set(values) - {"source", "method"})
    if missing:
        raise ParameterError(f"calibration {origin}: missing keys {missing}")
    if rolling_radius_m is not None and not values["rolling_radius_m"]:
        values["rolling_radius_m"] = rolling_radius_m
    return Calibration(**values)  # type: ignore[arg-type]
