"""What a campaign runs: every (scenario, seed) pair, with the settings all its runs share."""

from __future__ import annotations

from dataclasses import asdict, dataclass

from model.errors import ParameterError
from model.scenario import DRAINED_SUFFIX, list_scenarios, load_scenario

#: ``--matrix papers``: the papers' test matrix (the named scenarios, undrained)
MATRICES = {"papers": tuple(n for n in list_scenarios() if not n.endswith(DRAINED_SUFFIX))}


@dataclass(frozen=True)
class Settings:
    """What every run of a campaign shares; a stored run is reused only under equal settings.

    Parameters
    ----------
    distance_m : float, optional
        Path length of each run [m]; None for the scenario's own.
    calibration : str, optional
        Calibration file; None for the packaged one.
    protocol : str, optional
        The K3GN panel meter's protocol.
    """

    distance_m: float | None = None
    calibration: str | None = None
    protocol: str = "compoway"

    def as_dict(self) -> dict:
        """The settings as a dict (as stored with each run).

        Returns
        -------
        dict
            Field name to value.
        """
        return asdict(self)


@dataclass(frozen=True)
class Task:
    """One run: a scenario (name or TOML file, as given) and a seed, with its conditions.

    Parameters
    ----------
    scenario : str
        The scenario as given (name or TOML file).
    name : str
        The scenario's name.
    seed : int
        The run's seed.
    load_kn : float
        Wheel load [kN].
    inflation_reduction_pct : float
        Tyre inflation reduction [%].
    target_speed_kmh : float
        Target travel speed [km/h].
    terrain : str
        The terrain.
    """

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
        """The run's test conditions, as stored with its result.

        Returns
        -------
        dict
            Scenario name, load [kN], inflation reduction [%], target speed [km/h] and terrain.
        """
        return {
            "scenario": self.name,
            "load_kn": self.load_kn,
            "inflation_reduction_pct": self.inflation_reduction_pct,
            "target_speed_kmh": self.target_speed_kmh,
            "terrain": self.terrain,
        }


def seeds_of(n_seeds: int | None, seed_list: list[int] | None, first: int) -> list[int]:
    """``seed_list`` as given, or ``n_seeds`` seeds from ``first`` (the scenario's own seed) on.

    Parameters
    ----------
    n_seeds : int or None
        How many seeds (None: 1).
    seed_list : list of int or None
        The seeds, if given (duplicates left out).
    first : int
        The first seed.

    Returns
    -------
    list of int
        The seeds.

    Raises
    ------
    model.errors.ParameterError
        If ``n_seeds`` is below 1.
    """
    if seed_list:
        return list(dict.fromkeys(seed_list))
    n = 1 if n_seeds is None else n_seeds
    if n < 1:
        raise ParameterError(f"--seeds: must be at least 1, got {n}")
    return [first + i for i in range(n)]


def plan(
    scenarios: list[str], n_seeds: int | None, seed_list: list[int] | None, settings: Settings
) -> list[Task]:
    """The campaign's tasks, scenario by scenario.

    Parameters
    ----------
    scenarios : list of str
        Scenario names or TOML files.
    n_seeds : int or None
        Seeds per scenario (None: 1), from the scenario's own seed on.
    seed_list : list of int or None
        The seeds, if given instead.
    settings : Settings
        What every run shares.

    Returns
    -------
    list of Task
        The runs.

    Raises
    ------
    model.errors.ParameterError
        For a bad scenario or seed.
    """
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
