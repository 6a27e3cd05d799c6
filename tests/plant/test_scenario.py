"""Scenario loading: the built-in matrix, files with base + override, and every error case."""

from __future__ import annotations

from pathlib import Path

import pytest

from model.errors import ParameterError
from model.scenario import DEFAULT_SCENARIO, FaultSpec, Scenario, list_scenarios, load_scenario


def write(tmp_path: Path, text: str, name: str = "run.toml") -> str:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return str(path)


def test_matrix_names_cover_the_papers_tests() -> None:
    names = list_scenarios()
    for load in ("26", "34.5"):
        for pct in (0, 5, 10, 15):
            assert f"{load}kn-{pct}pct-12kmh" in names
            assert f"{load}kn-{pct}pct-12kmh-drained" in names
    for kmh in (6, 10, 12):
        assert f"26kn-15pct-{kmh}kmh" in names


def test_default_scenario_in_si_units() -> None:
    sc = load_scenario(DEFAULT_SCENARIO)
    assert sc.name == "26kn-15pct-12kmh"
    assert sc.load_n == 26_000.0
    assert sc.inflation_reduction == pytest.approx(0.15)
    assert sc.target_speed_mps == pytest.approx(12.0 / 3.6)
    assert (sc.terrain, sc.distance_m, sc.physics_rate_hz) == ("undrained", 200.0, 1000)
    assert sc.dt_ns == 1_000_000 and isinstance(sc.dt_ns, int)
    assert sc.faults == ()


def test_drained_suffix_changes_only_the_terrain() -> None:
    wet, dry = load_scenario("34.5kn-5pct-12kmh"), load_scenario("34.5kn-5pct-12kmh-drained")
    assert dry.terrain == "drained" and dry.name == "34.5kn-5pct-12kmh-drained"
    assert (dry.load_n, dry.inflation_reduction, dry.seed) == (wet.load_n, wet.inflation_reduction, wet.seed)


def test_seed_and_distance_overrides() -> None:
    sc = load_scenario("26kn-0pct-12kmh", seed=7, distance_m=50.0)
    assert (sc.seed, sc.distance_m) == (7, 50.0)


def test_file_with_base_and_overrides(tmp_path: Path) -> None:
    path = write(
        tmp_path,
        'base = "34.5kn-10pct-12kmh"\ntarget_speed_kmh = 6\nseed = 11\n'
        'faults = [{target = "radar", fault = "dropout", start_s = 10, end_s = 12.5}]\n',
    )
    sc = load_scenario(path)
    assert sc.name == "run"  # the file name when the file sets none
    assert sc.load_n == 34_500.0 and sc.inflation_reduction == pytest.approx(0.10)
    assert sc.target_speed_mps == pytest.approx(6 / 3.6) and sc.seed == 11
    assert sc.faults == (FaultSpec("radar", "dropout", 10.0, 12.5),)
    assert (sc.faults[0].start_ns, sc.faults[0].end_ns) == (10_000_000_000, 12_500_000_000)


def test_file_without_base_uses_the_default(tmp_path: Path) -> None:
    sc = load_scenario(write(tmp_path, 'name = "mine"\nterrain = "drained"\n'))
    assert sc.name == "mine" and sc.terrain == "drained" and sc.load_n == 26_000.0


def test_as_dict_round_trips_through_a_file(tmp_path: Path) -> None:
    sc = load_scenario("26kn-5pct-12kmh", seed=3)
    d = sc.as_dict()
    lines = [f"{k} = {v!r}".replace("'", '"') for k, v in d.items() if k != "faults"]
    again = load_scenario(write(tmp_path, "\n".join(lines) + "\n"))
    assert again == sc


def test_unknown_scenario_lists_the_known_ones() -> None:
    with pytest.raises(
        ParameterError, match=r"unknown scenario 'fast'.*known: 26kn-0pct-12kmh, .*26kn-15pct-12kmh"
    ):
        load_scenario("fast")


def test_malformed_toml_names_file_and_line(tmp_path: Path) -> None:
    path = write(tmp_path, "load_kn = 26\nseed = = 3\n")
    with pytest.raises(ParameterError, match=r"run\.toml'?: not valid TOML \(.*line 2"):
        load_scenario(path)


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(ParameterError, match=r"nothere\.toml'?: cannot be read"):
        load_scenario(str(tmp_path / "nothere.toml"))


def test_unknown_key_is_named(tmp_path: Path) -> None:
    with pytest.raises(ParameterError, match=r"run\.toml': speed_kmh = 12: unknown key$"):
        load_scenario(write(tmp_path, "speed_kmh = 12\n"))


def test_unknown_base_is_an_unknown_scenario(tmp_path: Path) -> None:
    with pytest.raises(ParameterError, match=r"unknown scenario 'nope'"):
        load_scenario(write(tmp_path, 'base = "nope"\n'))


@pytest.mark.parametrize(
    ("line", "message"),
    [
        ("load_kn = -26", "load_kn = -26: must be >= 1 kN (vehicle weight W;"),
        ("load_kn = 0", "load_kn = 0: must be >= 1 kN"),
        ("load_kn = 1e9", "load_kn = 1000000000.0: must be <= 200 kN"),
        ("load_kn = 1e-300", "load_kn = 1e-300: must be >= 1 kN"),
        ("load_kn = inf", "load_kn = inf: must be a finite number (vehicle weight W)"),
        ("load_kn = nan", "load_kn = nan: must be a finite number"),
        ('load_kn = "heavy"', "load_kn = 'heavy': must be a valid number (vehicle weight W)"),
        ("load_kn = true", "load_kn = True: must be a valid number"),
        ("target_speed_kmh = 0", "target_speed_kmh = 0: must be >= 2 km/h"),
        ("target_speed_kmh = 1e-300", "target_speed_kmh = 1e-300: must be >= 2 km/h"),
        ("target_speed_kmh = -6", "target_speed_kmh = -6: must be >= 2 km/h"),
        ("inflation_reduction_pct = 50", "inflation_reduction_pct = 50: must be < 50 %"),
        ("inflation_reduction_pct = -5", "inflation_reduction_pct = -5: must be >= 0 %"),
        ('terrain = "wet"', "terrain = 'wet': must be 'undrained' or 'drained'"),
        ("distance_m = 0", "distance_m = 0: must be >= 1 m"),
        ("distance_m = 1e-300", "distance_m = 1e-300: must be >= 1 m"),
        ("distance_m = 1e300", "distance_m = 1e+300: must be <= 10000 m"),
        ("seed = -1", "seed = -1: must be >= 0"),
        ("seed = 1.5", "seed = 1.5: must be a valid integer"),
        ("max_duration_s = -1", "max_duration_s = -1: must be > 0 s"),
        ("max_duration_s = inf", "max_duration_s = inf: must be a finite number"),
        ("max_duration_s = 1e300", "max_duration_s = 1e+300: must be <= 86400 s"),
        ("physics_rate_hz = 500", "physics_rate_hz = 500: must be >= 1000 Hz"),
        ("physics_rate_hz = 1000000000", "physics_rate_hz = 1000000000: must be <= 100000 Hz"),
        ("physics_rate_hz = 3000", "physics_rate_hz = 3000: must divide 1 s into whole nanoseconds"),
        ('physics_rate_hz = "1000"', "physics_rate_hz = '1000': must be a valid integer"),
        ("faults = 3", "faults = 3: must be a valid list"),
        ("faults = [3]", "faults[0] = 3: must be a valid dictionary"),
        (
            'faults = [{target = "gps", fault = "x", start_s = 0, end_s = 1}]',
            "faults[0].target = 'gps': must be 'torque', 'radar', 'pickup', 'k3gn' or 'can'",
        ),
        (
            'faults = [{target = "can", fault = "", start_s = 0, end_s = 1}]',
            "faults[0].fault = '': must have at least 1 character",
        ),
        (
            'faults = [{target = "can", fault = "busoff", start_s = 5, end_s = 5}]',
            "faults[0].end_s = 5.0: must be > start_s = 5.0 s",
        ),
        (
            'faults = [{target = "can", fault = "busoff", start_s = 1, end_s = nan}]',
            "faults[0].end_s = nan: must be > 0",
        ),
        (
            'faults = [{target = "can", fault = "busoff", start_s = 1, end_s = 1e300}]',
            "faults[0].end_s = 1e+300: must be <= 86400 s or inf",
        ),
        (
            'faults = [{target = "can", fault = "busoff", start_s = -1, end_s = 5}]',
            "faults[0].start_s = -1: must be >= 0 s",
        ),
        ('faults = [{target = "can", fault = "busoff", start_s = 1}]', "faults[0].end_s: missing"),
        (
            'faults = [{target = "can", fault = "b", start_s = 1, end_s = 2, x = 1}]',
            "faults[0].x = 1: unknown key",
        ),
        ("name = 3", "name = 3: must be a valid string"),
        ("base = 3", "base = 3: must be a valid string"),
    ],
)
def test_impossible_values_name_the_file_key_and_value(tmp_path: Path, line: str, message: str) -> None:
    path = write(tmp_path, line + "\n")
    with pytest.raises(ParameterError) as err:
        load_scenario(path)
    assert str(err.value).startswith(f"scenario file {path!r}: {message}"), str(err.value)
    assert "\n" not in str(err.value)


def test_direct_construction_is_checked_too() -> None:
    with pytest.raises(ParameterError, match=r"^scenario 'x': load_kn = -1.0: must be >= 1 kN"):
        Scenario(name="x", load_n=-1000.0, inflation_reduction=0.0, target_speed_mps=3.0)
