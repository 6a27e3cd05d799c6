"""What a campaign runs: every (scenario, seed) pair, with the settings all its runs share."""

from __future__ import annotations

from dataclasses import asdict, dataclass

from model.errors import ParameterError
from model.scenario import DRAINED_SUFFIX, list_scenarios, load_scenario

#: ``--matrix papers``: the papers' test matrix (the named scenarios, undrained)
MATRICES = {"papers": tuple(n for n in list_scenarios() if not n.endswith(DRAINED_SUFFIX))}


@dataclass(frozen=True)
class Settings:
    """What every run of a campaign shares; a stored run is reused only under equal settings."""

    distance_m: float | None = None
    calibration: str | None = None
    protocol: str = "compoway"

    def as_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class Task:
    """One run: a scenario (name or TOML file, as given) and a seed, with its conditions."""

    scenario: str
    name: str
    seed: int
    load_kn: float
    inflation_reduction_pct: float
    target_speed_kmh: float
    terrain: str

    @property
    def key(self) -> str:
        """The run's file stem in the campaign directory."""
        return f"{self.name}-seed{self.seed}"

    def conditions(self) -> dict:
        return {
            "scenario": self.name,
            "load_kn": self.load_kn,
            "inflation_reduction_pct": self.inflation_reduction_pct,
            "target_speed_kmh": self.target_speed_kmh,
            "terrain": self.terrain,
        }


def seeds_of(n_seeds: int | None, seed_list: list[int] | None, first: int) -> list[int]:
    """``seed_list`` as given, or ``n_seeds`` seeds from ``first`` (the scenario's own seed) on."""
    if seed_list:
        return list(dict.fromkeys(seed_list))
    n = 1 if n_seeds is None else n_seeds
    if n < 1:
        raise ParameterError(f"--seeds: must be at least 1, got {n}")
    return [first + i for i in range(n)]


def plan(
    scenarios: list[str], n_seeds: int | None, seed_list: list[int] | None, settings: Settings
) -> list[Task]:
    """The campaign's tasks, scenario by scenario; a bad scenario or seed is a ParameterError."""
    if not scenarios:
        raise ParameterError("--scenarios: no scenario given")
    tasks: list[Task] = []
    for given in dict.fromkeys(scenarios):
        base = load_scenario(given, distance_m=settings.distance_m)
        for seed in seeds_of(n_seeds, seed_list, base.seed):
            s = load_scenario(given, seed=seed, distance_m=settings.distance_m)
            tasks.append(
                Task(given, s.name, seed, s.load_kn, s.inflation_reduction_pct, s.target_speed_kmh, s.terrain)
            )
    keys = [t.key for t in tasks]
    if len(set(keys)) != len(keys):
        dup = next(k for k in keys if keys.count(k) > 1)
        raise ParameterError(f"--scenarios: two scenarios give the same run {dup!r}")
    return tasks
