"""Instrument parameters from instruments.toml: defaults load, bad input names the key and value."""

from __future__ import annotations

import tomllib
from dataclasses import replace
from pathlib import Path

import pytest

from model.errors import ParameterError
from sensors.pickup import WheelPickupParams
from sensors.radar import RadarParams
from sensors.torque import TorqueTransducerParams

DEFAULT_FILE = Path(__file__).parents[2] / "sensors" / "data" / "instruments.toml"
CLASSES = {"torque": TorqueTransducerParams, "radar": RadarParams, "pickup": WheelPickupParams}


def write_config(tmp_path: Path, section: str, **changes: object) -> Path:
    tables = tomllib.loads(DEFAULT_FILE.read_text(encoding="utf-8"))
    tables[section].update(changes)
    lines = []
    for name, table in tables.items():
        lines.append(f"[{name}]")
        lines += [
            f"{key} = {str(value).lower() if isinstance(value, bool) else repr(value)}"
            for key, value in table.items()
        ]
    path = tmp_path / "instruments.toml"
    path.write_text("\n".join(lines), encoding="utf-8")
    return path


@pytest.mark.parametrize("section", CLASSES)
def test_packaged_defaults_equal_the_file_and_round_trip(tmp_path: Path, section: str) -> None:
    cls = CLASSES[section]
    table = tomllib.loads(DEFAULT_FILE.read_text(encoding="utf-8"))[section]
    params = cls.from_config()
    assert {key: getattr(params, key) for key in table} == table
    assert cls.from_config(write_config(tmp_path, section)) == params


@pytest.mark.parametrize(
    ("section", "key", "value", "message"),
    [
        (
            "torque",
            "shaft_outer_diameter_m",
            -0.06,
            r"torque\.shaft_outer_diameter_m = -0\.06: must be >= 0\.001",
        ),
        ("torque", "shaft_inner_diameter_m", 0.07, r"torque\.shaft_inner_diameter_m = 0\.07: must be below"),
        ("torque", "amplifier_gain", 1.5, r"torque\.amplifier_gain = 1\.5: must be a valid integer"),
        ("torque", "filter_order", 3, r"torque\.filter_order = 3: must be <= 2"),
        ("torque", "excitation_v", True, r"torque\.excitation_v = True: must be a valid number"),
        ("radar", "pulses_per_m", 0.0, r"radar\.pulses_per_m = 0\.0: must be >= 1"),
        ("radar", "pulses_per_m", 1e300, r"radar\.pulses_per_m = 1e\+300: must be <= 10000"),
        ("torque", "shear_modulus_pa", 1e-300, r"torque\.shear_modulus_pa = 1e-300: must be >= 1e\+09"),
        ("pickup", "gear_ratio", float("inf"), r"pickup\.gear_ratio = inf: must be a finite number"),
        ("radar", "speed_noise_rms", "high", r"radar\.speed_noise_rms = 'high': must be a valid number"),
        ("pickup", "teeth", 0, r"pickup\.teeth = 0: must be >= 1"),
        ("pickup", "colour", "red", r"pickup\.colour = 'red': unknown key"),
    ],
)
def test_a_bad_value_names_its_file_key_and_value(tmp_path: Path, section, key, value, message) -> None:
    path = write_config(tmp_path, section, **{key: value})
    with pytest.raises(ParameterError, match=rf"^instrument config '{path}': {message}"):
        CLASSES[section].from_config(path)


def test_a_missing_key_or_section_is_named(tmp_path: Path) -> None:
    text = DEFAULT_FILE.read_text(encoding="utf-8").replace("teeth = 60\n", "")
    (tmp_path / "a.toml").write_text(text, encoding="utf-8")
    with pytest.raises(ParameterError, match=r"a\.toml': pickup\.teeth: missing$"):
        WheelPickupParams.from_config(tmp_path / "a.toml")
    (tmp_path / "b.toml").write_text("[radar]\n", encoding="utf-8")
    with pytest.raises(ParameterError, match=r"b\.toml': section \[torque\] is missing$"):
        TorqueTransducerParams.from_config(tmp_path / "b.toml")


def test_unreadable_or_malformed_files(tmp_path: Path) -> None:
    with pytest.raises(ParameterError, match="cannot be read"):
        RadarParams.from_config(tmp_path / "absent.toml")
    (tmp_path / "bad.toml").write_text("[radar\n", encoding="utf-8")
    with pytest.raises(ParameterError, match="not valid TOML"):
        RadarParams.from_config(tmp_path / "bad.toml")


def test_non_finite_values_are_refused() -> None:
    message = r"^instrument parameters: radar\.edge_jitter_s = nan: must be a finite number$"
    with pytest.raises(ParameterError, match=message):
        replace(RadarParams.from_config(), edge_jitter_s=float("nan"))
