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
from typing import Any, Literal

from pydantic import ConfigDict, Field, model_validator

from model.constants import DEFAULT_SCENARIO, NS_PER_S
from model.errors import ParameterError
from model.parameters import TERRAIN_CONDITIONS
from model.schema import Bound, FileModel, quantity, validate
from model.tomlfile import read_packaged_toml, read_user_toml

DRAINED_SUFFIX = "-drained"
FAULT_TARGETS = ("torque", "radar", "pickup", "k3gn", "can")
#: the bounds of a scenario's numbers (also those of the command line's --seed and --distance)
LOAD_KN = Bound("kN", ge=1.0, le=200.0, reason="a wheeled vehicle the papers' model applies to")
INFLATION_REDUCTION_PCT = Bound("%", ge=0.0, lt=50.0, reason="the tyre law holds below 50 %")
#: the logger's slip is undefined below 0.3 m/s (1.1 km/h): a slower target never gives a result
TARGET_SPEED_KMH = Bound("km/h", ge=2.0, le=60.0, reason="above the logger's 1.1 km/h slip threshold")
DISTANCE_M = Bound("m", ge=1.0, le=10_000.0, reason="the plant's terrain field is held in memory")
SEED = Bound("", ge=0, le=2**63 - 1, reason="numpy seeds are non-negative; recorded as int64")
DURATION_S = Bound("s", gt=0.0, le=86_400.0, reason="a day of simulated time; times held in int64 ns")
FAULT_TIME_S = Bound("s", ge=0.0, le=86_400.0, reason="within the longest run")
#: the plant steps at this rate in Python and the rig schedules every step of each simulated second:
#: 1e9 Hz asked for 3.7 GiB; 100 kHz is 100x the papers' 1 kHz and still holds a second in memory
PHYSICS_RATE_HZ = Bound("Hz", ge=1000, le=100_000, reason="the plant's step memory and time")


class FaultTable(FileModel):
    """One fault of a scenario: target, name, and the simulated times it is on [s]."""

    target: Literal[FAULT_TARGETS]  # type: ignore[valid-type]
    fault: str = Field(min_length=1, max_length=64)
    start_s: float = quantity(FAULT_TIME_S, "switch-on time")
    end_s: float = Field(gt=0.0, allow_inf_nan=True, description="switch-off time [s] (inf: never)")

    @model_validator(mode="after")
    def _ends_after_start(self) -> FaultTable:
        if not self.end_s > self.start_s:
            raise ValueError(f"end_s = {self.end_s!r}: must be > start_s = {self.start_s} s")
        if math.isfinite(self.end_s) and self.end_s > FAULT_TIME_S.le:  # type: ignore[operator]
            raise ValueError(f"end_s = {self.end_s!r}: must be <= {FAULT_TIME_S.le:g} s or inf")
        return self


#: the plant's soil: its own laws, or the papers' model (the identification's check mode)
PLANTS = ("field", "papers-model")
#: bounds of the check mode's soil (SI, as :class:`model.terrain.TerrainProperties` holds them)
SOIL_BOUNDS = {
    "k_p": Bound("N/m^3", gt=0.0, le=1e8, reason="pressure-sinkage modulus of a soil"),
    "m_m": Bound("N/m^3", gt=0.0, le=1e8, reason="pressure-sinkage modulus of a soil"),
    "c": Bound("Pa", ge=0.0, le=1e6, reason="cohesion of a soil"),
    "phi": Bound("rad", gt=0.0, lt=1.5707963267948966, reason="friction angle below 90 degrees"),
    "K_w": Bound("m", gt=0.0, le=1.0, reason="shear deformation modulus below the wheel's size"),
    "gamma": Bound("N/m^3", gt=0.0, le=1e5, reason="unit weight of a soil"),
}
SOIL_KEYS = tuple(SOIL_BOUNDS)


class SoilTable(FileModel):
    """The check mode's soil: Table 1 quantities [SI] overriding the condition's means."""

    k_p: float | None = quantity(SOIL_BOUNDS["k_p"], "pressure-sinkage k_p", default=None)
    m_m: float | None = quantity(SOIL_BOUNDS["m_m"], "pressure-sinkage m_m", default=None)
    c: float | None = quantity(SOIL_BOUNDS["c"], "cohesion", default=None)
    phi: float | None = quantity(SOIL_BOUNDS["phi"], "friction angle", default=None)
    K_w: float | None = quantity(SOIL_BOUNDS["K_w"], "shear deformation modulus", default=None)
    gamma: float | None = quantity(SOIL_BOUNDS["gamma"], "unit weight", default=None)


class ScenarioTable(FileModel):
    """The keys of a scenario (a table of ``scenarios.toml``, or a file merged over its base)."""

    load_kn: float = quantity(LOAD_KN, "vehicle weight W")
    inflation_reduction_pct: float = quantity(INFLATION_REDUCTION_PCT, "tyre inflation reduction")
    target_speed_kmh: float = quantity(TARGET_SPEED_KMH, "speed the driver holds")
    terrain: Literal[TERRAIN_CONDITIONS]  # type: ignore[valid-type]
    distance_m: float = quantity(DISTANCE_M, "path length")
    seed: int = quantity(SEED, "seed of every random stream")
    max_duration_s: float = quantity(DURATION_S, "safety limit on simulated time")
    physics_rate_hz: int = quantity(PHYSICS_RATE_HZ, "plant step rate")
    faults: list[FaultTable] = Field(default_factory=list)
    description: str = Field("", max_length=2000)
    plant: Literal[PLANTS] = "field"  # type: ignore[valid-type]
    papers_model_soil: SoilTable = Field(default_factory=SoilTable)

    @model_validator(mode="after")
    def _whole_ns_step(self) -> ScenarioTable:
        if NS_PER_S % self.physics_rate_hz:
            raise ValueError(
                f"physics_rate_hz = {self.physics_rate_hz}: must divide 1 s into whole nanoseconds"
            )
        return self


class _FileHead(FileModel):
    """A scenario file's own keys: its ``name`` (default: the file's stem) and the ``base`` it overrides."""

    model_config = ConfigDict(extra="allow")
    name: str | None = Field(None, min_length=1, max_length=200)
    base: str = DEFAULT_SCENARIO


@dataclass(frozen=True)
class FaultSpec:
    """A fault switched on at ``start_s`` and off at ``end_s`` (simulated time).

    Parameters
    ----------
    target : str
        The instrument or link that receives it (one of ``FAULT_TARGETS``).
    fault : str
        The fault's name, checked by that instrument's ``inject``.
    start_s : float
        Switch-on time [s of simulated time].
    end_s : float
        Switch-off time [s of simulated time] (inf: never).

    Raises
    ------
    ParameterError
        Naming the fault, for a value a scenario file may not hold.
    """

    target: str
    fault: str
    start_s: float
    end_s: float

    def __post_init__(self) -> None:
        validate(FaultTable, self.as_dict(), f"fault {self.fault!r}")

    def as_dict(self) -> dict[str, Any]:
        """The fault with the keys of a scenario file.

        Returns
        -------
        dict
            ``target``, ``fault``, ``start_s`` and ``end_s``.
        """
        return {"target": self.target, "fault": self.fault, "start_s": self.start_s, "end_s": self.end_s}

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

    Parameters
    ----------
    name : str
        Scenario name.
    load_n : float
        Vehicle weight W [N] (26 or 34.5 kN in the papers).
    inflation_reduction : float
        Fractional reduction of the tyre inflation pressure [-].
    target_speed_mps : float
        Speed the driver holds [m/s].
    terrain : {'undrained', 'drained'}, default 'undrained'
        Terrain condition.
    distance_m : float, default 200.0
        Path length [m].
    seed : int, default 2009
        Seed of every random stream of the run.
    max_duration_s : float, default 300.0
        Safety limit on simulated time [s].
    physics_rate_hz : int, default 1000
        Plant step rate [Hz].
    faults : tuple of FaultSpec, default ()
        Injected faults.
    description : str, default ''
        Free text.
    plant : {'field', 'papers-model'}, default 'field'
        ``"field"`` or the check mode ``"papers-model"``.
    papers_model_soil : tuple of (str, float), default ()
        (key, SI value) pairs overriding Table 1 means in the check mode.

    Raises
    ------
    ParameterError
        Naming the scenario, the key and the value, for a value a scenario file may not hold.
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
        table = self.as_dict()
        del table["name"]
        validate(ScenarioTable, table, f"scenario {self.name!r}")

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
        """The scenario with the keys of a scenario file (for recordings and ``--json`` output).

        Returns
        -------
        dict
            The keys of a scenario file, in its units; ``plant`` and ``papers_model_soil`` only for the
            check mode.
        """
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
            "faults": [f.as_dict() for f in self.faults],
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
    """Names of the built-in scenarios.

    Returns
    -------
    list of str
        Those of ``scenarios.toml``, then their ``-drained`` twins.
    """
    names = list(_catalogue()["scenario"])
    return names + [n + DRAINED_SUFFIX for n in names if not n.endswith(DRAINED_SUFFIX)]


def _build(where: str, name: str, table: dict[str, Any]) -> Scenario:
    t = validate(ScenarioTable, table, where)
    return Scenario(
        name=name,
        load_n=t.load_kn * 1e3,
        inflation_reduction=t.inflation_reduction_pct / 100.0,
        target_speed_mps=t.target_speed_kmh / 3.6,
        terrain=t.terrain,
        distance_m=t.distance_m,
        seed=t.seed,
        max_duration_s=t.max_duration_s,
        physics_rate_hz=t.physics_rate_hz,
        faults=tuple(FaultSpec(f.target, f.fault, f.start_s, f.end_s) for f in t.faults),
        description=t.description,
        plant=t.plant,
        papers_model_soil=tuple((k, v) for k, v in t.papers_model_soil.model_dump().items() if v is not None),
    )


def _named_table(name: str) -> dict[str, Any]:
    catalogue = _catalogue()
    scenarios = catalogue["scenario"]
    drained = name.endswith(DRAINED_SUFFIX) and name.removesuffix(DRAINED_SUFFIX) in scenarios
    key = name.removesuffix(DRAINED_SUFFIX) if drained else name
    if key not in scenarios:
        raise ParameterError(f"unknown scenario {name!r} (known: {', '.join(list_scenarios())})")
    table = {**catalogue["defaults"], **scenarios[key]}
    return {**table, "terrain": "drained"} if drained else table


def _file_table(path: Path) -> tuple[str, dict[str, Any]]:
    where = f"scenario file {str(path)!r}"
    table = read_user_toml(path, "scenario file")
    head = validate(_FileHead, table, where)
    try:
        base = _named_table(head.base)
    except ParameterError as exc:
        raise ParameterError(f"{where}: base = {head.base!r}: {exc}") from None
    overrides = {k: v for k, v in table.items() if k not in ("name", "base")}
    return head.name or path.stem, {**base, **overrides}


def load_scenario(
    name_or_path: str, *, seed: int | None = None, distance_m: float | None = None, plant: str | None = None
) -> Scenario:
    """A built-in scenario by name, or a scenario file (``.toml``), optionally with a new seed/length.

    Parameters
    ----------
    name_or_path : str
        A built-in scenario's name, or the path of a scenario file.
    seed : int, optional
        Seed replacing the scenario's.
    distance_m : float, optional
        Path length [m] replacing the scenario's.
    plant : {'field', 'papers-model'}, optional
        Plant replacing the scenario's.

    Returns
    -------
    Scenario
        The scenario, SI units inside.

    Raises
    ------
    ParameterError
        For an unknown name (listing the known ones), an unreadable or malformed file (with the
        line), an unknown key or an impossible value (naming the file, the key and the value).
    """
    path = Path(name_or_path)
    if name_or_path in list_scenarios() or path.suffix != ".toml":
        name, table = name_or_path, _named_table(name_or_path)
        where = f"scenario {name!r}"
    else:
        (name, table), where = _file_table(path), f"scenario file {name_or_path!r}"
    if seed is not None:
        table = {**table, "seed": seed}
    if distance_m is not None:
        table = {**table, "distance_m": distance_m}
    if plant is not None:
        table = {**table, "plant": plant}
    return _build(where, name, table)
