"""Field-run scenarios: vehicle load, tyre inflation, target speed, terrain, seed, limits and faults.

Named scenarios (the papers' test matrix) live in ``model/data/scenarios.toml``; any name also exists
with the suffix ``-drained`` (the same run on drained peat). A scenario file uses the same keys as a
table there, may name a ``base`` scenario and override some of its keys, and is parsed with
``tomllib`` (never evaluated). Keys (units in the name): ``load_kn``, ``inflation_reduction_pct``,
``target_speed_kmh``, ``terrain``, ``distance_m``, ``seed``, ``max_duration_s``, ``physics_rate_hz``,
``faults`` (a list of tables with ``target``, ``fault``, ``start_s``, ``end_s``), ``description``,
``plant`` (``"field"``, the default: the plant's own soil laws; ``"papers-model"``: the check mode
whose traction is the papers' model, with ``papers_model_soil``, a table of Table 1 quantities in SI
units ``k_p, m_m, c, phi, K_w, gamma`` overriding the condition's Table 1 means); a file may also
set ``name`` and ``base``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path
from typing import Any

from model.errors import ParameterError
from model.parameters import TERRAIN_CONDITIONS
from model.tomlfile import read_packaged_toml, read_user_toml

DEFAULT_SCENARIO = "26kn-15pct-12kmh"
DRAINED_SUFFIX = "-drained"
FAULT_TARGETS = ("torque", "radar", "pickup", "k3gn", "can")
MIN_PHYSICS_RATE_HZ = 1000
NS_PER_S = 1_000_000_000
_SCENARIO_KEYS = frozenset(
    {
        "load_kn",
        "inflation_reduction_pct",
        "target_speed_kmh",
        "terrain",
        "distance_m",
        "seed",
        "max_duration_s",
        "physics_rate_hz",
        "faults",
        "description",
        "plant",
        "papers_model_soil",
    }
)
PLANTS = ("field", "papers-model")
SOIL_KEYS = ("k_p", "m_m", "c", "phi", "K_w", "gamma")
_FILE_KEYS = _SCENARIO_KEYS | {"name", "base"}
_FAULT_KEYS = ("target", "fault", "start_s", "end_s")


@dataclass(frozen=True)
class FaultSpec:
    """A fault switched on at ``start_s`` and off at ``end_s`` [s of simulated time].

    ``target`` is the instrument or link that receives it (one of ``FAULT_TARGETS``); ``fault`` is the
    fault's name, checked by that instrument's ``inject``.
    """

    target: str
    fault: str
    start_s: float
    end_s: float

    def __post_init__(self) -> None:
        if self.target not in FAULT_TARGETS:
            raise ParameterError(
                f"fault: unknown target {self.target!r} (expected one of {', '.join(FAULT_TARGETS)})"
            )
        if not isinstance(self.fault, str) or not self.fault:
            raise ParameterError(f"fault: fault must be a non-empty string, got {self.fault!r}")
        if not (math.isfinite(self.start_s) and self.start_s >= 0.0):
            raise ParameterError(f"fault {self.fault!r}: start_s must be >= 0 s, got {self.start_s}")
        if not self.end_s > self.start_s:
            raise ParameterError(
                f"fault {self.fault!r}: end_s must be > start_s = {self.start_s} s, got {self.end_s}"
            )

    @property
    def start_ns(self) -> int:
        """Switch-on time [ns]."""
        return round(self.start_s * NS_PER_S)

    @property
    def end_ns(self) -> int | float:
        """Switch-off time [ns] (``math.inf`` for a fault that never ends)."""
        return self.end_s if math.isinf(self.end_s) else round(self.end_s * NS_PER_S)


@dataclass(frozen=True)
class Scenario:
    """One field run, SI units inside.

    :load_n: vehicle weight W [N] (26 or 34.5 kN in the papers); :inflation_reduction: fractional
    reduction of the tyre inflation pressure [-]; :target_speed_mps: speed the driver holds [m/s];
    :terrain: 'undrained' or 'drained'; :distance_m: path length [m]; :seed: seed of every random
    stream of the run; :max_duration_s: safety limit on simulated time [s]; :physics_rate_hz: plant
    step rate [Hz]; :faults: injected faults; :plant: ``"field"`` or the check mode ``"papers-model"``;
    :papers_model_soil: (key, SI value) pairs overriding Table 1 means in the check mode.
    """

    name: str
    load_n: float
    inflation_reduction: float
    target_speed_mps: float
    terrain: str = "undrained"
    distance_m: float = 200.0
    seed: int = 2009
    max_duration_s: float = 300.0
    physics_rate_hz: int = 1000
    faults: tuple[FaultSpec, ...] = field(default_factory=tuple)
    description: str = ""
    plant: str = "field"
    papers_model_soil: tuple[tuple[str, float], ...] = ()

    def __post_init__(self) -> None:
        where = f"scenario {self.name!r}"
        if not (math.isfinite(self.load_n) and self.load_n > 0.0):
            raise ParameterError(f"{where}: load_kn must be > 0 kN, got {self.load_n / 1e3:g}")
        if not 0.0 <= self.inflation_reduction < 0.5:
            raise ParameterError(
                f"{where}: inflation_reduction_pct must be in [0, 50) %, got {self.inflation_reduction_pct:g}"
            )
        if not (math.isfinite(self.target_speed_mps) and self.target_speed_mps > 0.0):
            raise ParameterError(f"{where}: target_speed_kmh must be > 0 km/h, got {self.target_speed_kmh:g}")
        if self.terrain not in TERRAIN_CONDITIONS:
            raise ParameterError(
                f"{where}: terrain must be one of {', '.join(TERRAIN_CONDITIONS)}, got {self.terrain!r}"
            )
        if not (math.isfinite(self.distance_m) and self.distance_m > 0.0):
            raise ParameterError(f"{where}: distance_m must be > 0 m, got {self.distance_m:g}")
        if self.plant not in PLANTS:
            raise ParameterError(f"{where}: plant must be one of {', '.join(PLANTS)}, got {self.plant!r}")
        for key, value in self.papers_model_soil:
            if key not in SOIL_KEYS or not (math.isfinite(value) and value > 0.0):
                raise ParameterError(
                    f"{where}: papers_model_soil.{key} must be a positive number, got {value!r}"
                )
        if self.seed < 0:
            raise ParameterError(f"{where}: seed must be >= 0, got {self.seed}")
        if not (math.isfinite(self.max_duration_s) and self.max_duration_s > 0.0):
            raise ParameterError(f"{where}: max_duration_s must be > 0 s, got {self.max_duration_s:g}")
        if self.physics_rate_hz < MIN_PHYSICS_RATE_HZ or NS_PER_S % self.physics_rate_hz:
            raise ParameterError(
                f"{where}: physics_rate_hz must be >= {MIN_PHYSICS_RATE_HZ} Hz and divide 1 s into whole "
                f"nanoseconds, got {self.physics_rate_hz}"
            )

    @property
    def load_kn(self) -> float:
        """Vehicle weight [kN]."""
        return self.load_n / 1e3

    @property
    def target_speed_kmh(self) -> float:
        """Target speed [km/h]."""
        return self.target_speed_mps * 3.6

    @property
    def inflation_reduction_pct(self) -> float:
        """Inflation reduction [%]."""
        return self.inflation_reduction * 100.0

    @property
    def dt_ns(self) -> int:
        """Physics step [ns]."""
        return NS_PER_S // self.physics_rate_hz

    @property
    def max_duration_ns(self) -> int:
        """Safety limit on simulated time [ns]."""
        return round(self.max_duration_s * NS_PER_S)

    def as_dict(self) -> dict[str, Any]:
        """The scenario with the keys of a scenario file (for recordings and ``--json`` output)."""
        return {
            "name": self.name,
            "load_kn": self.load_kn,
            "inflation_reduction_pct": self.inflation_reduction_pct,
            "target_speed_kmh": self.target_speed_kmh,
            "terrain": self.terrain,
            "distance_m": self.distance_m,
            "seed": self.seed,
            "max_duration_s": self.max_duration_s,
            "physics_rate_hz": self.physics_rate_hz,
            "faults": [
                {"target": f.target, "fault": f.fault, "start_s": f.start_s, "end_s": f.end_s}
                for f in self.faults
            ],
            "description": self.description,
            **self._plant_keys(),
        }

    def _plant_keys(self) -> dict[str, Any]:
        """The check mode's keys (absent for the default plant, so that its files stay as they were)."""
        if self.plant == "field":
            return {}
        return {"plant": self.plant, "papers_model_soil": dict(self.papers_model_soil)}


@cache
def _catalogue() -> dict[str, Any]:
    return read_packaged_toml("model", "data/scenarios.toml")


def list_scenarios() -> list[str]:
    """Names of the built-in scenarios: those of ``scenarios.toml``, then their ``-drained`` twins."""
    names = list(_catalogue()["scenario"])
    return names + [n + DRAINED_SUFFIX for n in names if not n.endswith(DRAINED_SUFFIX)]


def _number(where: str, key: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ParameterError(f"{where}: {key} must be a number, got {value!r}")
    return float(value)


def _integer(where: str, key: str, value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise ParameterError(f"{where}: {key} must be an integer, got {value!r}")
    return value


def _string(where: str, key: str, value: Any) -> str:
    if not isinstance(value, str):
        raise ParameterError(f"{where}: {key} must be a string, got {value!r}")
    return value


def _faults(where: str, value: Any) -> tuple[FaultSpec, ...]:
    if not isinstance(value, list):
        raise ParameterError(f"{where}: faults must be a list of tables, got {value!r}")
    out = []
    for item in value:
        if not isinstance(item, dict):
            raise ParameterError(f"{where}: each fault must be a table, got {item!r}")
        unknown = sorted(set(item) - set(_FAULT_KEYS))
        missing = [k for k in _FAULT_KEYS if k not in item]
        if unknown or missing:
            raise ParameterError(
                f"{where}: fault {item!r} needs exactly the keys {', '.join(_FAULT_KEYS)}"
                + (f"; unknown: {', '.join(unknown)}" if unknown else "")
                + (f"; missing: {', '.join(missing)}" if missing else "")
            )
        out.append(
            FaultSpec(
                target=_string(where, "fault target", item["target"]),
                fault=_string(where, "fault name", item["fault"]),
                start_s=_number(where, "start_s", item["start_s"]),
                end_s=_number(where, "end_s", item["end_s"]),
            )
        )
    return tuple(out)


def _check_keys(where: str, table: dict[str, Any], allowed: frozenset[str]) -> None:
    unknown = sorted(set(table) - allowed)
    if unknown:
        raise ParameterError(
            f"{where}: unknown key {unknown[0]!r} (expected one of {', '.join(sorted(allowed))})"
        )


def _build(name: str, table: dict[str, Any]) -> Scenario:
    where = f"scenario {name!r}"
    missing = [k for k in ("load_kn", "inflation_reduction_pct", "target_speed_kmh") if k not in table]
    if missing:
        raise ParameterError(f"{where}: missing key {missing[0]!r}")
    return Scenario(
        name=name,
        load_n=_number(where, "load_kn", table["load_kn"]) * 1e3,
        inflation_reduction=_number(where, "inflation_reduction_pct", table["inflation_reduction_pct"])
        / 100.0,
        target_speed_mps=_number(where, "target_speed_kmh", table["target_speed_kmh"]) / 3.6,
        terrain=_string(where, "terrain", table["terrain"]),
        distance_m=_number(where, "distance_m", table["distance_m"]),
        seed=_integer(where, "seed", table["seed"]),
        max_duration_s=_number(where, "max_duration_s", table["max_duration_s"]),
        physics_rate_hz=_integer(where, "physics_rate_hz", table["physics_rate_hz"]),
        faults=_faults(where, table["faults"]),
        description=_string(where, "description", table.get("description", "")),
        plant=_string(where, "plant", table.get("plant", "field")),
        papers_model_soil=_soil(where, table.get("papers_model_soil", {})),
    )


def _soil(where: str, value: Any) -> tuple[tuple[str, float], ...]:
    if not isinstance(value, dict):
        raise ParameterError(f"{where}: papers_model_soil must be a table, got {value!r}")
    unknown = sorted(set(value) - set(SOIL_KEYS))
    if unknown:
        raise ParameterError(
            f"{where}: papers_model_soil: unknown key {unknown[0]!r} (expected one of {', '.join(SOIL_KEYS)})"
        )
    return tuple((k, _number(where, f"papers_model_soil.{k}", value[k])) for k in SOIL_KEYS if k in value)


def _named_table(name: str) -> dict[str, Any]:
    catalogue = _catalogue()
    scenarios = catalogue["scenario"]
    drained = name.endswith(DRAINED_SUFFIX) and name.removesuffix(DRAINED_SUFFIX) in scenarios
    key = name.removesuffix(DRAINED_SUFFIX) if drained else name
    if key not in scenarios:
        raise ParameterError(f"unknown scenario {name!r} (known: {', '.join(list_scenarios())})")
    table = {**catalogue["defaults"], **scenarios[key]}
    _check_keys(f"scenario {name!r} in scenarios.toml", table, _SCENARIO_KEYS)
    return {**table, "terrain": "drained"} if drained else table


def _file_table(path: Path) -> tuple[str, dict[str, Any]]:
    table = read_user_toml(path, "scenario file")
    _check_keys(f"scenario file {str(path)!r}", table, _FILE_KEYS)
    base = _string(f"scenario file {str(path)!r}", "base", table.get("base", DEFAULT_SCENARIO))
    name = _string(f"scenario file {str(path)!r}", "name", table.get("name", path.stem))
    overrides = {k: v for k, v in table.items() if k not in ("name", "base")}
    return name, {**_named_table(base), **overrides}


def load_scenario(
    name_or_path: str, *, seed: int | None = None, distance_m: float | None = None, plant: str | None = None
) -> Scenario:
    """A built-in scenario by name, or a scenario file (``.toml``), optionally with a new seed/length.

    Raises ``ParameterError`` for an unknown name (listing the known ones), an unreadable or malformed
    file (with the line), an unknown key or an impossible value (naming the key and the value).
    """
    path = Path(name_or_path)
    if name_or_path in list_scenarios() or path.suffix != ".toml":
        name, table = name_or_path, _named_table(name_or_path)
    else:
        name, table = _file_table(path)
    if seed is not None:
        table = {**table, "seed": seed}
    if distance_m is not None:
        table = {**table, "distance_m": distance_m}
    if plant is not None:
        table = {**table, "plant": plant}
    return _build(name, table)
